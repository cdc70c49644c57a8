# tools/reliability's Python tools that can be checked without a HIL run: thread_stalls.py (the gap
# bookkeeping on scripted samples, and the tool on a live child process).
cahsor_python_unittest(reliability_python_unittest ${CMAKE_SOURCE_DIR}/tools/reliability/tests)
