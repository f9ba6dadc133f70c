"""The wheel's build hook: compiles slcompile's C kernels (slcompile/native/build.py) and puts
the library in the wheel, which is then tagged for this platform."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface


class NativeBuildHook(BuildHookInterface):
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if self.target_name != "wheel":
            return
        path = Path(self.root) / "slcompile" / "native" / "build.py"
        spec = importlib.util.spec_from_file_location("slcompile_native_build", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        library = module.build(path.parent)
        build_data["pure_python"] = False
        build_data["infer_tag"] = True
        build_data["force_include"][str(library)] = f"slcompile/native/{library.name}"
