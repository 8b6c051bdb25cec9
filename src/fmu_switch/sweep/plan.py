"""The runs of a sweep, computed from their indices: values, run id and FMU, a chunk at a time.

A sweep of a million runs is never held whole. Run ``i``'s values come from
:meth:`~fmu_switch.sweep.spec.SweepSpec.points_range`, its id from the flat
parameters of the sweep's first run with run ``i``'s values put in
(:func:`~fmu_switch.sweep.worker.run_id_of`: no scenario built a run, 15 us
instead of 80), so the submitting process plans a chunk as the workers need
it and holds one chunk, whatever the run count. Every chunk's first run is
checked against the full :func:`~fmu_switch.sweep.worker.run_id`; a scenario
kind whose parameters do not merge that way is planned the slow way.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..errors import SweepFileError
from .spec import RunSpec, SweepSpec
from .worker import run_id, run_id_of

__all__ = ["Plan", "plan_runs", "PLAN_CHUNK"]

#: runs planned (values and ids computed, written to the store's plan) at a time
PLAN_CHUNK = 4096


def _fmu_payload(spec: SweepSpec, first) -> dict:
    """The FMU of every run of ``spec`` as ``{"digest", "name", "data", "mapping"}``.

    Every run of a sweep plays the same plant: a user's FMU, the arm's, or the
    reference FMU of the first run (rigid or compliant; a wrist value set in one
    run is set in all of them).
    """
    from ..arm.kinds import arm_kind
    from ..interface import reference_fmu, reference_fmu_name
    if spec.fmu is not None:
        path = Path(spec.fmu)
        _check_plant(spec, first, path)
    else:
        arm = arm_kind(first)
        path = Path(arm.fmu() if arm else reference_fmu(reference_fmu_name(first)))
    data = path.read_bytes()
    return {"digest": hashlib.sha256(data).hexdigest(), "name": path.name, "data": data, "mapping": {}}


def _check_plant(spec: SweepSpec, first, path: Path) -> None:
    """A user's FMU that lacks what the runs need is refused by name before any run, as ``simulate`` refuses it."""
    from ..arm.kinds import arm_kind
    from ..errors import FmuError
    arm = arm_kind(first)
    try:
        if arm is not None:
            arm.check_plant(path)
        else:
            from ..plant import PlantFMU
            PlantFMU(path).close()
    except FmuError as exc:
        raise SweepFileError(f"{spec.source}: fmu = {str(path)!r} cannot play scenario "
                             f"`{spec.scenario.name}`: {exc}") from None


class Plan:
    """The runs of a sweep, by index: ``plan.chunk(start, stop)`` -> list of :class:`RunSpec`.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.

    Attributes
    ----------
    size : int
        Runs in the expansion (duplicates included).
    payload : dict
        The FMU every run plays: ``{"digest", "name", "data", "mapping"}``.
    fmu : str
        Its SHA-256.
    """

    def __init__(self, spec: SweepSpec):
        self.spec = spec
        self.size = len(spec)
        first = spec.scenario_for(spec.point(0))
        self.payload = _fmu_payload(spec, first)
        self.fmu = self.payload["digest"]
        self._template = first.parameters()
        self._profile = first.profile
        self._merge = True

    @property
    def provenance(self) -> dict:
        """What every run of the sweep ran: the law as written, the FMU, the base scenario, the versions.

        Kept in the store's ``provenance`` table; each stored run names it.
        """
        import io
        import zipfile
        from xml.etree import ElementTree

        from ..provenance import package_version, scenario_provenance
        from .worker import RESULT_VERSION
        spec = self.spec
        with zipfile.ZipFile(io.BytesIO(self.payload["data"])) as z:
            root = ElementTree.fromstring(z.read("modelDescription.xml"))
        guid = root.get("guid") or root.get("instantiationToken")
        law = spec.controller_provenance or {"law": "paper (3a)/(3b)"}    # loaded once, with the file
        path = str(spec.fmu) if spec.fmu is not None else self.payload["name"] + " (reference FMU)"
        return {"controller": law, "fmu": {"path": path, "guid": guid, "sha256": self.fmu},
                "scenario": scenario_provenance(spec.scenario_source or spec.scenario, spec.fixed),
                "switch_on": spec.switch_on, "measurement": "ideal", "version": package_version(),
                "result_version": RESULT_VERSION}

    @property
    def key(self) -> str:
        """Hash of the sweep's definition: its expansion, base scenario, FMU bytes, law and result version.

        The store resumes a plan of the same key and starts anew on another.
        """
        from .store import scenario_doc
        from .worker import RESULT_VERSION
        d = {k: v for k, v in self.spec.to_dict().items() if k not in ("source", "fmu", "batch", "map")}
        doc = {"spec": d, "base": scenario_doc(self.spec.scenario), "fmu": self.fmu, "version": RESULT_VERSION}
        return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]

    def _full_id(self, point: dict) -> str:
        return run_id(self.spec.scenario_for(point), self.fmu, self.spec.switch_on,
                      controller=self.spec.controller_identity)

    def _merged_id(self, point: dict) -> str:
        return run_id_of({**self._template, **point}, self._profile, self.fmu, self.spec.switch_on,
                         controller=self.spec.controller_identity)

    def chunk(self, start: int, stop: int) -> list[RunSpec]:
        """Runs ``start .. stop - 1`` with their ids.

        Parameters
        ----------
        start, stop : int
            ``0 <= start <= stop <= size``.
        """
        points = self.spec.points_range(start, stop)
        if self._merge and points and self._merged_id(points[0]) != self._full_id(points[0]):
            self._merge = False                   # pragma: no cover - no shipped scenario kind needs it
        ident = self._merged_id if self._merge else self._full_id
        return [RunSpec(start + i, ident(p), p, self.fmu) for i, p in enumerate(points)]

    def chunks(self, start: int = 0, size: int | None = None):
        """The runs from ``start`` on, a chunk of ``size`` at a time.

        Parameters
        ----------
        start : int
            First index.
        size : int, optional
            Runs per chunk; default :data:`PLAN_CHUNK`.
        """
        size = size or PLAN_CHUNK
        for a in range(start, self.size, size):
            yield self.chunk(a, min(a + size, self.size))


def plan_runs(spec: SweepSpec) -> tuple[list[RunSpec], dict]:
    """Every run of a sweep at once (duplicates merged) and its FMU payload: for small sweeps and tests.

    :func:`~fmu_switch.sweep.runner.run_sweep` never calls it: it plans a chunk
    at a time (:class:`Plan`).

    Parameters
    ----------
    spec : SweepSpec
        The sweep.

    Returns
    -------
    (list of RunSpec, dict)
        The runs in order, each with its index in the expansion (a duplicate
        keeps its first index), and ``digest -> {"digest", "name", "data", "mapping"}``.
    """
    plan = Plan(spec)
    runs, seen = [], set()
    for chunk in plan.chunks():
        for r in chunk:
            if r.run_id not in seen:
                seen.add(r.run_id)
                runs.append(r)
    return runs, {plan.fmu: plan.payload}
