"""The FMU C layer as package data: pyproject.toml installs this folder as pamarm.c_layer
(found by pamarm.resources.c_layer()); src/ holds the C sources, include/ the FMI headers."""
