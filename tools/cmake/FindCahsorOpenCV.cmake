# OpenCV without the 800 MB libopencv-dev meta package: Debian's per-module -dev packages
# (core, imgproc, imgcodecs, videoio) ship headers and .so links but no OpenCVConfig.cmake.
# Defines OpenCV_LIBS as imported targets. Uses OpenCVConfig.cmake when one is installed.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio)
if(OpenCV_FOUND)
  return()
endif()
find_path(CAHSOR_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
set(OpenCV_LIBS "")
foreach(_m core imgproc imgcodecs videoio)
  find_library(CAHSOR_OPENCV_${_m} opencv_${_m} REQUIRED)
  add_library(cahsor_opencv_${_m} SHARED IMPORTED GLOBAL)
  set_target_properties(cahsor_opencv_${_m} PROPERTIES
    IMPORTED_LOCATION ${CAHSOR_OPENCV_${_m}}
    INTERFACE_INCLUDE_DIRECTORIES ${CAHSOR_OPENCV_INCLUDE})
  list(APPEND OpenCV_LIBS cahsor_opencv_${_m})
endforeach()
set(OpenCV_FOUND TRUE)
