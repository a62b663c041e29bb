"""The Modelica library as package data: pyproject.toml installs this folder as
pamarm.modelica_library (found by pamarm.resources.modelica_library()); PAMArm/ is the
Modelica package."""
