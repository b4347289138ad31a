"""Onboard C code generation for the linear MPC and the NMPC.

``generate`` functions of :mod:`~mpc_parafoil.codegen.lmpc` and :mod:`~mpc_parafoil.codegen.nmpc`
write a C99 library ``pf_<name>`` (libc and libm only, no allocation after init) with the API
``pf_<name>_init``, ``pf_<name>_step``, ``pf_<name>_reset``; :mod:`~mpc_parafoil.codegen.common`
builds and measures it, :mod:`~mpc_parafoil.codegen.ctypes_controller` flies it in the Python
loop, :mod:`~mpc_parafoil.codegen.command` is the ``mpc-parafoil codegen`` subcommand. See
``docs/codegen.md``.
"""

from typing import TYPE_CHECKING

from mpc_parafoil._lazy import exports

if TYPE_CHECKING:
    from mpc_parafoil.codegen.common import CodegenError, GeneratedLibrary

__all__ = ["CodegenError", "GeneratedLibrary"]

__getattr__ = exports(__name__, {
    "CodegenError": "mpc_parafoil.codegen.common",
    "GeneratedLibrary": "mpc_parafoil.codegen.common",
})
