"""Print the install prefixes of the casadi and pinocchio wheels of this interpreter (for CMake)."""

import importlib.metadata
import importlib.util
import pathlib

casadi_dir = pathlib.Path(importlib.util.find_spec("casadi").origin).parent
pinocchio_prefix = pathlib.Path(
    importlib.metadata.distribution("libpinocchio").locate_file("cmeel.prefix")
)
print(f"{casadi_dir.as_posix()};{pinocchio_prefix.as_posix()}", end="")
