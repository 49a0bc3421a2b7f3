"""Packaging beyond what pyproject.toml can say statically: the firmware tree ships in the wheel.

``firmware/`` (the tree flashed to a board) is installed as the package ``omnihoming_fw``, with its
data files (board descriptions, worlds, READMEs), so that an installed ``homing`` can build a
board's image and run the virtual board. An editable install (``make install``) maps
``omnihoming_fw`` onto the checkout's ``firmware/`` instead, so a flash takes the working tree.
Everything else about the project is in pyproject.toml.
"""

from setuptools import find_packages, setup

#: Folders of the firmware tree that hold only data (no ``__init__.py``): each is listed as a
#: package of its own with its files as that package's data, as setuptools wants a folder Python
#: could import (otherwise it warns that the folder "would be ignored").
FIRMWARE_DATA_FOLDERS = {"boards.virtual.worlds": ["*.json"]}
FIRMWARE_PACKAGES = (["omnihoming_fw"] + ["omnihoming_fw." + name for name in find_packages("firmware")]
                     + ["omnihoming_fw." + name for name in FIRMWARE_DATA_FOLDERS])

#: The MicroPython programs the bench runs on the unix port (real files, not host modules: a folder
#: without ``__init__.py``, listed like the firmware's data folders, its README as data).
BENCH_PROBES = "omnihoming.bench.probes"

setup(
    packages=(find_packages("host", include=["omnihoming", "omnihoming.*"]) + [BENCH_PROBES]
              + FIRMWARE_PACKAGES),
    package_dir={"": "host", "omnihoming_fw": "firmware"},
    package_data={"omnihoming_fw": ["*.md", "ruff.toml", "boards/*/*.json", "boards/*/*.md"],
                  BENCH_PROBES: ["*.md"],
                  **{"omnihoming_fw." + name: files for name, files in FIRMWARE_DATA_FOLDERS.items()}},
    exclude_package_data={"": ["__pycache__/*", "*.pyc"]},
)
