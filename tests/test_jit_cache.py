"""The compile cache: where it lives, the notice before a long compile, one compile per source
across concurrent processes, and the one-shot ``simulate(..., compile=True)`` memo."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import casadi as ca
import pytest

from mpc_parafoil import jit
from mpc_parafoil.jit import CompileError, cache_dir, find_compiler


def _has_compiler() -> bool:
    try:
        find_compiler()
    except CompileError:
        return False
    return True


@pytest.mark.parametrize(
    ("env", "expected"),
    [({"MPC_PARAFOIL_CACHE": "own", "XDG_CACHE_HOME": "xdg"}, "own"),
     ({"XDG_CACHE_HOME": "xdg"}, "xdg/mpc_parafoil"),
     ({"XDG_CACHE_HOME": "relative/xdg"}, "home/.cache/mpc_parafoil"),
     ({}, "home/.cache/mpc_parafoil")],
    ids=["own-variable-first", "xdg", "relative-xdg-ignored", "home"],
)
def test_cache_dir_order(env: dict[str, str], expected: str, tmp_path: Path,
                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MPC_PARAFOIL_CACHE", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for name, value in env.items():
        # relative values stay relative (the XDG spec ignores those); others under tmp_path
        monkeypatch.setenv(name, value if value.startswith("relative") else str(tmp_path / value))
    assert cache_dir() == tmp_path / expected
    assert cache_dir().is_dir()


def _function(name: str, n: int) -> ca.Function:
    x = ca.SX.sym("x", n)
    return ca.Function(name, [x], [ca.sin(x) * ca.cos(x[::-1])], ["x"], ["y"])


@pytest.mark.cc
def test_notice_before_a_long_compile_only(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    if not _has_compiler():
        pytest.skip("no C compiler")
    monkeypatch.setenv("MPC_PARAFOIL_CACHE", str(tmp_path))
    jit.library(_function("small_fn", 3))
    assert capsys.readouterr().err == ""  # a few hundred bytes of C: no notice
    monkeypatch.setattr(jit, "NOTICE_SOURCE_BYTES", 0)  # every compile counts as long
    jit.library(_function("long_fn", 4), what="the test function")
    err = capsys.readouterr().err.splitlines()
    assert err == [f"mpc-parafoil: compiling the test function (first run only, cached in "
                   f"{tmp_path})"]
    jit.library(_function("long_fn", 4), what="the test function")
    assert capsys.readouterr().err == ""  # cached: nothing to announce


@pytest.mark.cc
def test_concurrent_processes_compile_once(tmp_path: Path) -> None:
    """Two processes wanting the same library: the compiler runs once (a wrapper logs each run
    and sleeps so that the second process arrives during the first one's compile)."""
    if not _has_compiler():
        pytest.skip("no C compiler")
    log = tmp_path / "cc.log"
    wrapper = tmp_path / "cc-wrapper"
    wrapper.write_text(f'#!/bin/sh\necho run >> "{log}"\nsleep 2\nexec {find_compiler()} "$@"\n')
    wrapper.chmod(wrapper.stat().st_mode | stat.S_IEXEC)
    cache = tmp_path / "cache"
    script = textwrap.dedent("""
        import casadi as ca
        from mpc_parafoil.jit import compiled
        x = ca.SX.sym("x", 3)
        f = compiled(ca.Function("shared_fn", [x], [ca.exp(x)], ["x"], ["y"]))
        print(float(f([0.0, 1.0, 2.0])[1]))
    """)
    env = {**os.environ, "MPC_PARAFOIL_CACHE": str(cache), "CC": str(wrapper)}
    procs = [subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert [float(o[0]) for o in outs] == pytest.approx([2.718281828459045] * 2, rel=1e-15)
    assert log.read_text().split() == ["run"], "the source was compiled more than once"
    assert len(list(cache.glob("shared_fn_*.so"))) == 1


@pytest.mark.cc
def test_one_shot_simulate_reuses_its_compiled_simulator(monkeypatch: pytest.MonkeyPatch) -> None:
    """A second ``simulate(..., compile=True)`` of the same model and step builds nothing: the
    C generator (which a new Simulator runs for each of its Functions) is not called again."""
    if not _has_compiler():
        pytest.skip("no C compiler")
    from mpc_parafoil import build_model, load_vehicle, release_state, simulate

    model = build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")
    first = simulate(model, release_state(50.0), (0.1, 0.2), t_final=1.0, compile=True)
    calls = []
    original = jit.library

    def counting(*args: object, **kwargs: object) -> Path:
        calls.append(args)
        return original(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(jit, "library", counting)  # the simulator compiles through jit
    second = simulate(model, release_state(50.0), (0.1, 0.2), t_final=1.0, compile=True)
    assert calls == []
    assert (second.x == first.x).all()  # same compiled code, same bits
    simulate(model, release_state(50.0), (0.1, 0.2), t_final=1.0, dt=0.02, compile=True)
    assert calls, "another step must build its own Simulator"
