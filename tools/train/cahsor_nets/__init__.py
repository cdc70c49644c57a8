"""CAHSOR reference networks, weight-file export and golden vectors.

Importing the package is cheap: only ``nets``, ``export`` and ``golden`` import torch, and only
when they are imported themselves. ``container`` needs numpy alone.
"""
