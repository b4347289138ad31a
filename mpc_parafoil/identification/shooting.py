"""Shooting segments of the identification model, with exact sensitivities.

A segment starts from a free state ``z0`` (12 rigid-body states and 2 brake deflections) and
runs :attr:`ParametricModel.step` over ``L`` log rows. With ``sens=True`` it carries the exact
Jacobian ``S = d z / d [z0, theta, wind]`` of the discrete map along (forward sensitivities of
the RK4 steps, ``S+ = (dF/dz) S + [0, dF/dtheta, dF/dwind]``) and returns the outputs' Jacobians
``dy/d[z0, theta, wind]`` at every row: what Gauss-Newton needs, without finite differences.
The per-row Function is compiled to native code when a C compiler is present
(:func:`mpc_parafoil.jit.compiled`), otherwise CasADi's virtual machine runs it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.identification.parametric import CHANNELS, NZ, ParametricModel, theta_symbol
from mpc_parafoil.jit import CompileError, compiled

__all__ = ["SegmentOutput", "SegmentRunner"]

Array = npt.NDArray[np.float64]
NY = len(CHANNELS)


@dataclass(frozen=True)
class SegmentOutput:
    """One segment's simulation.

    Attributes
    ----------
    y : (L, 13) array
        Outputs at rows 1..L of the segment (row 0 is its start), without the gyro bias.
    z : (L, 14) array
        States at rows 1..L.
    dy : (L, 13, nd) array or None
        ``dy/d[z0, theta, wind]`` at each row (``nd = 14 + n_params + 3``).
    s_end : (14, nd) array or None
        ``dz_L/d[z0, theta, wind]``.
    """

    y: Array
    z: Array
    dy: Array | None
    s_end: Array | None


class SegmentRunner:
    """Builds (once per length) and runs the segment Functions of a :class:`ParametricModel`.

    Parameters
    ----------
    model : ParametricModel
        The parametric model.
    compile : bool
        Compile the per-row Functions to native code (falls back to the VM without a compiler).
    """

    def __init__(self, model: ParametricModel, compile: bool = True) -> None:
        self.model = model
        self.nd = NZ + model.n_params + 3
        self.compiled_ok = False
        sens, plain = self._row_functions()
        if compile:
            try:
                # -O0: the straight-line code compiles in seconds (-O1 takes ~6x longer for a
                # 2.5x faster row), and compilation dominates one identification
                sens, plain = compiled(sens, ("-O0",)), compiled(plain, ("-O0",))
                self.compiled_ok = True
            except CompileError:
                self.compiled_ok = False
        self._sens_row, self._plain_row = sens, plain
        self._cache: dict[tuple[int, bool], ca.Function] = {}

    def _row_functions(self) -> tuple[ca.Function, ca.Function]:
        m = self.model
        n = m.n_params
        z, S = ca.SX.sym("z", NZ), ca.SX.sym("S", NZ, self.nd)
        cmd, dt = ca.SX.sym("cmd", 2), ca.SX.sym("dt")
        th, w = theta_symbol(n), ca.SX.sym("wind", 3)
        zero = ca.SX.zeros(3)
        z1 = m.step(z, cmd, th, w, dt)
        y1 = m.output(z1, w, zero)
        A = ca.jacobian(z1, z)
        B = ca.jacobian(z1, ca.vertcat(th, w))
        S1 = A @ S + ca.horzcat(ca.SX.zeros(NZ, NZ), B)
        zs = ca.SX.sym("zs", NZ)
        ys = m.output(zs, w, zero)
        jac_out = ca.Function("jac_out", [zs, w], [ca.jacobian(ys, zs), ca.jacobian(ys, w)])
        Hz, Hw = jac_out(z1, w)
        dy = Hz @ S1 + ca.horzcat(ca.SX.zeros(NY, NZ + n), Hw)
        sens = ca.Function("ident_row_sens", [z, S, cmd, dt, th, w], [z1, S1, y1, dy],
                           ["z", "S", "cmd", "dt", "theta", "wind"], ["z1", "S1", "y", "dy"],
                           {"cse": True})
        plain = ca.Function("ident_row", [z, cmd, dt, th, w], [z1, y1],
                            ["z", "cmd", "dt", "theta", "wind"], ["z1", "y"], {"cse": True})
        return sens, plain

    def _function(self, length: int, sens: bool) -> ca.Function:
        key = (length, sens)
        if key not in self._cache:
            if sens:
                acc = self._sens_row.mapaccum(f"ident_seg_acc_{length}", length, [0, 1], [0, 1])
                ins = [ca.MX.sym(acc.name_in(i), acc.size_in(i)) for i in range(acc.n_in())]
                z, S, y, dy = acc(*ins)
                # only the last sensitivity block leaves the Function (less to convert)
                f = ca.Function(f"ident_seg_sens_{length}", ins, [z, S[:, -self.nd:], y, dy],
                                acc.name_in(), ["z_rows", "S_end", "y", "dy"])
            else:
                f = self._plain_row.mapaccum(f"ident_seg_{length}", length, [0], [0])
            self._cache[key] = f
        return self._cache[key]

    def run(self, z0: Array, cmd: Array, dt: Array, theta: Array, wind: Array,
            sens: bool) -> SegmentOutput:
        """Simulate one segment.

        Parameters
        ----------
        z0 : (14,) array
            Start state.
        cmd : (L, 2) array
            Commands of rows 0..L-1 (each held over the step that follows it).
        dt : (L,) array
            Step lengths, s.
        theta : (n_params,) array
            Parameter values.
        wind : (3,) array
            Wind north-east-up, m/s.
        sens : bool
            Also return the sensitivities.
        """
        length = int(dt.size)
        f = self._function(length, sens)
        args = [ca.DM(z0)]
        if sens:
            args.append(ca.DM(np.hstack([np.eye(NZ), np.zeros((NZ, self.nd - NZ))])))
        args += [ca.DM(cmd.T), ca.DM(dt.reshape(1, -1)), ca.DM(theta), ca.DM(wind)]
        out = f.call(args)
        z = _array(out[0]).T
        if not sens:
            return SegmentOutput(y=_array(out[1]).T, z=z, dy=None, s_end=None)
        y = _array(out[2]).T
        dy = _array(out[3]).reshape(NY, length, self.nd).transpose(1, 0, 2)
        return SegmentOutput(y=y, z=z, dy=dy, s_end=_array(out[1]))


def _array(m: ca.DM) -> Array:
    """``np.asarray(m)``, a third faster for the dense outputs of the segment Functions (their
    column-major nonzeros read straight into numpy)."""
    if not m.is_dense():
        return np.asarray(m)
    return np.fromiter(m.nonzeros(), float, m.numel()).reshape(m.size2(), m.size1()).T
