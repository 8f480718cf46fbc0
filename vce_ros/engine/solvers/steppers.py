"""One adapter per solver over its compiled loops: the same small interface for each.

A stepper owns the kernels' fixed inputs (``flowpath.Model``: its engine's scales are
updated in place when health or flight condition change them) and the solver's ``Work``
arrays (beside the shared station table ``st`` and aux array ``ax``), and offers
``advance`` (n steps at held commands), ``run_inputs`` (per-step commands with a trace),
``state_vector`` (for settling), ``describe`` (failure text), ``snapshot`` / ``restore``
(the last good state), ``retrim`` (re-seed at a steady point) and ``volume_labels``. A
failed step never leaves a broken state behind: the compiled loops restore the state
before it and go on.
"""
import numpy as np

from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.solvers import improved, improved_run, nr, volumetric
from vce_ros.engine.solvers.flowpath import N_TRACE
from vce_ros.engine.solvers.status import NOT_CONVERGED, OK, STATUS_TEXT
from vce_ros.engine.solvers.steady import kernel_model

VOLUME_RANGE_M3 = (1e-6, 1000.0)  # a virtual volume's size (the duct volumes are 0.02..0.3)


def _plain(array) -> bool:
    """True for a writeable C-contiguous 2-D float64 array (as the plant's commands and trace)."""
    return (array.dtype == np.float64 and array.ndim == 2 and array.flags.c_contiguous
            and array.flags.writeable)


def _on_plain_arrays(run, amb, inputs, t0, st, ax, rows):
    """``run(amb, inputs, t0, st, ax, rows)`` with ``_plain`` command and trace arrays.

    The kernels are compiled (and cached) for one layout, the plain one: a strided, read-only
    or other-dtype array would have numba compile a solver's whole loop again for its type
    (about a minute). Such arrays are run as plain copies instead, the trace copied back
    into ``rows``; the steps are the same.
    """
    if _plain(inputs) and _plain(rows):
        return run(amb, inputs, t0, st, ax, rows)
    trace = np.zeros(np.shape(rows))
    result = run(amb, np.array(inputs, dtype=np.float64, order="C"), t0, st, ax, trace)
    rows[...] = trace
    return result


def _compiled_entry(kernel, args):
    """The compiled entry of numba ``kernel`` for ``args`` (None before it is compiled).

    Called directly it skips the dispatcher's typing of every argument on each call (about
    5 us for the ``Model`` tuple, against a CLM_ImV step of 6 us): the stepper calls it for
    the same ambient, station and aux arrays (its command and trace arrays are always
    ``_plain``: ``_on_plain_arrays``).
    """
    overload = kernel.overloads.get(tuple(kernel.typeof_pyval(a) for a in args))
    return None if overload is None else overload.entry_point


class NRStepper:
    """CLM_NR: Newton-Raphson matching each step, speeds integrated explicitly."""

    volume_labels = ()
    volumes = np.zeros(0)

    def __init__(self, engine, x, msv, step_s):
        self.model, self.step_s = kernel_model(engine), step_s
        self.work = nr.new_work(x, msv)
        self.x, self.msv = self.work.x, self.work.msv

    def advance(self, cond, st, ax, n):
        """N steps at cond's commands; returns (worst status, residual, failures, where, 0)."""
        status, err = nr.run_steps(self.model, cond.amb, cond.u, self.step_s, self.work, st,
                                   ax, n)
        return status, err, int(status != OK), -1, 0

    def run_inputs(self, amb, inputs, t0, st, ax, rows):
        """Per-step commands; returns (worst status, last residual, failures, where, 0)."""
        return _on_plain_arrays(self._run_plain, amb, inputs, t0, st, ax, rows)

    def _run_plain(self, amb, inputs, t0, st, ax, rows):
        """``run_inputs`` with ``_plain`` arrays."""
        failures = nr.run_inputs(self.model, amb, inputs, self.step_s, t0, self.work, st, ax,
                                 rows)
        return (NOT_CONVERGED if failures else OK), float(rows[-1, -1]), failures, -1, 0

    def state_vector(self):
        """PRs and speeds."""
        return self.x.copy()

    def describe(self, status, where):
        """Failure text."""
        return STATUS_TEXT.get(status, "failed")

    def snapshot(self):
        """Copies of the state arrays."""
        return self.x.copy(), self.msv.copy()

    def restore(self, saved):
        """Back to a snapshot."""
        self.x[:], self.msv[:] = saved
        self.work.jac[0, 0] = 0.0

    def retrim(self, st, x_nr, msv):
        """Re-seed at a steady NR point (unknowns ``x_nr``, MSV opening ``msv``)."""
        self.restore((x_nr, np.array([msv])))


class VolumetricStepper:
    """CLM_V (module ``volumetric``) or CLM_ImV (module ``improved``, its loop Jacobian kept).

    ``explicit``: CLM_ImV's volumes by explicit Euler (the paper's update, ``improved``);
    ``implicit``: by backward Euler on their mass and energy (conservative, CLM_ImV only).
    """

    def __init__(self, engine, improved_method, volumes, st, x_nr, msv, step_s,
                 explicit=False, implicit=False):
        self.model, self.step_s = kernel_model(engine), step_s
        self.mod = improved if improved_method else volumetric
        self._run = improved_run.run_inputs if improved_method else volumetric.run_inputs
        self.volume_labels = self.mod.VOLUME_LABELS
        vols = np.array(volumes, dtype=float)
        n = len(self.volume_labels)
        low, high = VOLUME_RANGE_M3
        if vols.shape != (n,) or not np.all((vols >= low) & (vols <= high)):
            raise InputError(f"volumes {shown(list(volumes))}: {n} sizes of {low:g}..{high:g} "
                             f"m^3 ({', '.join(self.volume_labels)}) are required")
        x = self.mod.initial_state(st, x_nr, msv)
        if implicit and not improved_method:
            raise InputError("conservative volumes: only the improved solver has them (CLM_V "
                             "updates its six volumes semi-implicitly, one state at a time)")
        self.work = (improved.new_work(vols, x, explicit, implicit) if improved_method
                     else volumetric.new_work(vols, x))
        self.x, self.volumes = self.work.x, self.work.vols
        self._rows = np.zeros((0, N_TRACE))
        # (amb, st, ax, the kernel's compiled entry for them and plain command and trace
        # arrays: ``_compiled_entry``)
        self._entry = (None, None, None, None)

    def advance(self, cond, st, ax, n):
        """N steps at cond's commands; returns what ``run_inputs`` returns."""
        if len(self._rows) < n:  # grown, never shrunk: the plant's chunk size varies a tick
            self._rows = np.zeros((n, N_TRACE))
        return self.run_inputs(cond.amb, np.tile(cond.u, (n, 1)), 0.0, st, ax, self._rows[:n])

    def run_inputs(self, amb, inputs, t0, st, ax, rows):
        """Per-step commands; returns (worst status, residual, failures, where, split).

        ``split``: steps taken in sub-steps (CLM_ImV only).
        """
        return _on_plain_arrays(self._run_plain, amb, inputs, t0, st, ax, rows)

    def _run_plain(self, amb, inputs, t0, st, ax, rows):
        """``run_inputs`` with ``_plain`` arrays, by the kept compiled entry when it is known."""
        args = (self.model, amb, inputs, self.step_s, float(t0), self.work, st, ax, rows)
        known = self._entry
        if known[0] is amb and known[1] is st and known[2] is ax:
            return known[3](*args)
        result = self._run(*args)
        entry = _compiled_entry(self._run, args)
        if entry is not None:
            self._entry = (amb, st, ax, entry)
        return result

    def state_vector(self):
        """Speeds and volume pressures and temperatures."""
        return self.x[:self.mod.N_DYNAMIC].copy()

    def describe(self, status, where):
        """Failure text naming the step, the volume and the volume sizes."""
        return self.mod.describe(status, where, self.step_s, self.volumes)

    def snapshot(self):
        """Copy of the state vector."""
        return (self.x.copy(),)

    def restore(self, saved):
        """Back to a snapshot."""
        self.x[:] = saved[0]
        if self.mod is improved:
            self.work.jac[0, 0] = self.work.lin[0] = 0.0  # fresh Jacobians at the restored state
            self.work.u_last[:] = np.nan  # the commands before the restored state are not known

    def retrim(self, st, x_nr, msv):
        """Re-seed at a steady NR point: volumes (and loop) at its stations."""
        self.restore((self.mod.initial_state(st, x_nr, msv),))
