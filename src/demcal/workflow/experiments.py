"""Which virtual experiments a project can calibrate, and how one job runs in a worker.

An :class:`ExperimentKind` says what the project file may set for an experiment (its
``settings`` with their dimensions), which dotted parameter paths a design may vary
(``parameters``: ``particle_particle.static_friction``, ``particle.youngs_modulus``...) and
which responses it returns. Its ``runner`` is an import string ("module:function"), not a
function object, because a job is executed in another process or on another machine (Dask),
where only importable names travel.

A runner takes the job dictionary (JSON: materials, interactions, settings, profile, the
parameter values, seed, output folder) and returns a :class:`demcal.experiments.Result`.

>>> {"drop", "funnel", "incline_rollout", "incline_slide", "lifted_cylinder"} <= set(KINDS)
True
>>> KINDS["lifted_cylinder"].parameters["particle_particle.static_friction"]
'dimensionless'
"""

from __future__ import annotations

import dataclasses
import importlib
import os
import time
import traceback
from dataclasses import dataclass, field

from demcal.core.errors import bad_value
from demcal.materials import schema

__all__ = ["KINDS", "ExperimentKind", "apply_parameters", "execute_job", "register_experiment",
           "register_kind_family"]

# the calibratable fields and their dimensions come from the one parameter schema
_PAIR_FIELDS = schema.calibratable("pair")
_MATERIAL_FIELDS = schema.calibratable("material")


@dataclass(frozen=True)
class ExperimentKind:
    """A calibratable experiment: names, dimensions and the import path of its runner."""

    name: str
    runner: str
    parameters: dict[str, str]
    settings: dict[str, str]
    responses: dict[str, str]
    materials: tuple[str, ...] = ("particle", "wall")
    interactions: tuple[str, ...] = ("particle_particle", "particle_wall")
    profile_fields: dict[str, str] = field(default_factory=dict)
    params_class: str = ""  # "module:Class" of the settings record, built at load time to check them
    shapes: bool = False  # its runner takes multi-sphere particles ([experiment.shape], a template)


class _Kinds(dict):
    """Registered kinds, plus families resolved from their name (``python:mod:fn``, ``command: ...``).

    A family is a prefix and a factory that builds the :class:`ExperimentKind` from the full
    name; the factory raises ValueError (saying what is allowed) for a name it cannot serve.
    """

    families: dict = {}

    def _family(self, name):
        if isinstance(name, str) and not dict.__contains__(self, name):
            for prefix, factory in self.families.items():
                if name.startswith(prefix):
                    dict.__setitem__(self, name, factory(name))
                    break

    def __contains__(self, name) -> bool:
        self._family(name)
        return dict.__contains__(self, name)

    def __getitem__(self, name):
        self._family(name)
        return dict.__getitem__(self, name)


KINDS: dict[str, ExperimentKind] = _Kinds()


def register_kind_family(prefix: str, factory) -> None:
    """Serve every kind name starting with ``prefix`` by ``factory(name) -> ExperimentKind``."""
    _Kinds.families[prefix] = factory


def register_experiment(kind: ExperimentKind) -> ExperimentKind:
    """Make ``kind`` available to project files (``[experiment] kind = name``).

    Tests register analytic stand-ins this way; the runner must be importable by the workers.
    """
    if not isinstance(kind, ExperimentKind):
        raise bad_value("kind", kind, "an ExperimentKind")
    KINDS[kind.name] = kind
    return kind


def _material_paths(names, interactions) -> dict[str, str]:
    out = {f"{m}.{f}": d for m in names for f, d in _MATERIAL_FIELDS.items()}
    out.update({f"{i}.{f}": d for i in interactions for f, d in _PAIR_FIELDS.items()})
    return out


#: The pile responses, the default target first: ``angle_silhouette_deg`` is the side view through
#: the photo pipeline, i.e. what the labs of seeds 000 and 002 measured (a photograph, segmented,
#: its boundary fitted). ``angle_deg`` (flank profiles from particle positions) reads lower on
#: small piles; benchmarks/README.md (pile protocol) shows how the two converge with pile size.
_PILE_RESPONSES = {"angle_silhouette_deg": "angle", "angle_deg": "angle", "pile_height_m": "length"}


register_experiment(ExperimentKind(
    name="lifted_cylinder",
    runner="demcal.workflow.experiments:run_lifted_cylinder",
    parameters=_material_paths(("particle",), ("particle_particle", "particle_wall")),
    settings={
        "inner_diameter": "length", "outer_diameter": "length", "tube_height": "length",
        "count": "count", "fill_height": "length", "mean_diameter": "length",
        "std_diameter": "length", "lift_speed": "speed", "plate_half_size": "length",
        "rest_speed": "speed", "settle_time_max": "time", "lift_time_max": "time",
        "relax_time_max": "time", "check_interval": "time", "n_planes": "count",
    },
    responses=_PILE_RESPONSES,
    profile_fields={"stiffness_factor": "dimensionless", "lift_speed_factor": "dimensionless"},
    params_class="demcal.experiments.lifted_cylinder:LiftedCylinder",
))


register_experiment(ExperimentKind(
    name="funnel",
    runner="demcal.workflow.experiments:run_funnel",
    parameters=_material_paths(("particle",), ("particle_particle", "particle_wall")),
    settings={
        "mass": "mass", "count": "count", "fill_time": "time", "mean_diameter": "length",
        "std_diameter": "length", "top_diameter": "length", "outlet_diameter": "length",
        "cone_height": "length", "outlet_height": "length", "base_diameter": "length",
        "rest_speed": "speed", "time_max": "time", "check_interval": "time", "clog_window": "time",
        "n_planes": "count",
    },
    responses=_PILE_RESPONSES,
    profile_fields={"stiffness_factor": "dimensionless"},
    params_class="demcal.experiments.funnel:Funnel",
))


# the single-particle tests: only the particle material and the particle-wall pair matter
register_experiment(ExperimentKind(
    name="drop",
    runner="demcal.workflow.experiments:run_drop",
    parameters=_material_paths(("particle",), ("particle_wall",)),
    settings={"height": "length", "diameter": "length"},
    responses={"rebound_height": "length", "restitution": "dimensionless"},
    interactions=("particle_wall",),
    profile_fields={"stiffness_factor": "dimensionless"},
))


# the tilt rate (deg/s) keeps its default, 2 deg/s: a project file has no unit for a rate
register_experiment(ExperimentKind(
    name="incline_slide",
    runner="demcal.workflow.experiments:run_incline_slide",
    parameters=_material_paths(("particle",), ("particle_wall",)),
    settings={"count": "count", "diameter": "length", "std_diameter": "length", "start_angle": "angle",
              "max_angle": "angle", "slip_speed": "speed", "settle_time": "time"},
    responses={"sliding_angle_deg": "angle", "static_friction": "dimensionless", "motion_angle_deg": "angle"},
    interactions=("particle_wall",),
    profile_fields={"stiffness_factor": "dimensionless"},
))


register_experiment(ExperimentKind(
    name="cell_disc",
    runner="demcal.workflow.experiments:run_cell_disc",
    parameters=_material_paths(("particle",), ("particle_particle", "particle_wall", "particle_brush")),
    settings={
        "disc_diameter": "length", "cells": "count", "cell_diameter": "length", "cell_depth": "length",
        "chamfer": "length", "pitch_radius": "length", "box_length": "length", "box_width": "length",
        "box_height": "length", "wall_clearance": "length", "brush_rows": "count",
        "brush_row_spacing": "length", "brush_gap": "length", "port_width": "length",
        "release_depth": "length", "speed_rpm": "dimensionless", "seed_count": "count",
        "mean_diameter": "length", "std_diameter": "length", "cells_to_count": "count",
        "settle_time": "time", "time_max": "time", "belt_spacing": "length", "box_angle": "angle",
        "hole_directions": "count", "base_segments": "count", "bristle_diameter": "length",
        "bristle_length": "length", "bristle_packing": "dimensionless", "bristle_damping": "dimensionless",
        "brush_segment": "length", "cell_segments": "count",
    },
    responses={"qualified_rate": "percent", "multiple_rate": "percent",
               "missed_rate": "percent", "quality_of_feed_index": "percent",
               "multiple_index": "percent", "miss_index": "percent",
               "precision_cv": "percent"},
    materials=("particle", "wall", "brush"),
    interactions=("particle_particle", "particle_wall", "particle_brush"),
    profile_fields={"stiffness_factor": "dimensionless"},
))


register_experiment(ExperimentKind(
    name="incline_rollout",
    runner="demcal.workflow.experiments:run_incline_rollout",
    parameters=_material_paths(("particle",), ("particle_wall",)),
    settings={"ramp_length": "length", "ramp_angle": "angle", "diameter": "length", "flat_length": "length",
              "width": "length", "rest_speed": "speed", "time_max": "time"},
    responses={"roll_distance_m": "length", "rolling_friction_eq10": "dimensionless",
               "rolling_friction_kink_model": "dimensionless"},
    interactions=("particle_wall",),
    profile_fields={"stiffness_factor": "dimensionless"},
))


register_experiment(ExperimentKind(
    name="seed_wheel",
    runner="demcal.workflow.experiments:run_seed_wheel",
    parameters=_material_paths(("particle",), ("particle_particle", "particle_hopper", "particle_wheel",
                                               "particle_board")),
    settings={
        "wheel_diameter": "length", "wheel_width": "length", "holes": "count", "hole_diameter": "length",
        "hole_depth": "length", "hopper_length": "length", "hopper_height": "length",
        "wall_clearance": "length", "board_gap": "length", "release_angle": "angle",
        "release_depth": "length", "speed_rpm": "dimensionless", "seed_count": "count",
        "mean_diameter": "length", "std_diameter": "length", "cells_to_count": "count",
        "settle_time": "time", "time_max": "time", "belt_spacing": "length", "hole_directions": "count",
        "board_segments": "count",
    },
    responses=KINDS["cell_disc"].responses,
    materials=("particle", "hopper", "wheel", "board"),
    interactions=("particle_particle", "particle_hopper", "particle_wheel", "particle_board"),
    profile_fields={"stiffness_factor": "dimensionless"},
))


# the user's own CAD assembly as a seed meter (metering helper): its parts, seed box and rotor come
# from [stages.validation.assembly] (job["assembly"]); these are the counting rule's scalars
register_experiment(ExperimentKind(
    name="cad_meter",
    runner="demcal.workflow.experiments:run_cad_meter",
    parameters=_material_paths(("particle",), ("particle_particle", "particle_wall")),
    settings={
        "cells": "count", "pitch_radius": "length", "cell_diameter": "length", "cell_depth": "length",
        "cell_top": "length", "first_cell_angle": "angle", "fill_angle": "angle", "count_angle": "angle",
        "release_height": "length", "speed_rpm": "dimensionless", "seed_count": "count",
        "mean_diameter": "length", "std_diameter": "length", "cells_to_count": "count", "settle_time": "time",
        "time_max": "time", "belt_spacing": "length",
    },
    responses=KINDS["cell_disc"].responses,
    materials=("particle", "wall"),
    interactions=("particle_particle", "particle_wall"),
    profile_fields={"stiffness_factor": "dimensionless"},
))


def apply_parameters(job: dict) -> tuple[dict, dict]:
    """(materials, interactions) of ``job`` with its parameter values put in at their paths.

    >>> apply_parameters({"materials": {}, "interactions": {"pp": {"static_friction": 0.3}},
    ...                   "parameters": {"pp.static_friction": 0.5}})[1]
    {'pp': {'static_friction': 0.5}}
    """
    mats = {k: dict(v) for k, v in job.get("materials", {}).items()}
    pairs = {k: dict(v) for k, v in job.get("interactions", {}).items()}
    for path, value in job.get("parameters", {}).items():
        head, _, leaf = path.partition(".")
        target = mats.get(head, pairs.get(head))
        if target is None or not leaf:
            raise bad_value("parameter path", path, f"<one of {sorted(mats) + sorted(pairs)}>.<field>")
        if head in mats and leaf == "youngs_modulus":
            target.pop("shear_modulus", None)  # a new E replaces the derived G
        target[leaf] = float(value)
    return mats, pairs


def _run_pile(module_name: str, params_cls: str, job: dict):
    """Run a pile experiment (lifted cylinder, funnel) from a job dictionary."""
    from demcal.experiments import Profile
    from demcal.materials.params import Material

    module = importlib.import_module(f"demcal.experiments.{module_name}")
    mats, pairs = apply_parameters(job)
    particle, wall = (Material(**mats[k]) for k in ("particle", "wall"))
    prof = job.get("profile", {})
    profile = Profile(prof.get("name", "project"), stiffness_factor=prof.get("stiffness_factor", 1.0),
                      lift_speed_factor=prof.get("lift_speed_factor", 1.0))
    params = getattr(module, params_cls)(**job.get("settings", {}))
    extra = {}
    if job.get("shape"):  # [experiment.shape]: multi-sphere seeds fitted to the measured L x W x T
        from demcal.particles.seed_shape import template_from_shape

        extra["template"] = template_from_shape(job["shape"])
    return module.run(particle, wall, particle_particle=pairs["particle_particle"],
                      particle_wall=pairs["particle_wall"], params=params, profile=profile,
                      rolling_model=job.get("rolling_model", "standard"), seed=int(job["seed"]),
                      threads=job.get("threads", 1), output_dir=job.get("output_dir"), **extra)


def _single(job: dict):
    """(particle, wall, particle_wall, profile) of a single-particle job."""
    from demcal.experiments import Profile
    from demcal.materials.params import Material

    mats, pairs = apply_parameters(job)
    particle, wall = (Material(**mats[k]) for k in ("particle", "wall"))
    prof = job.get("profile", {})
    profile = Profile(prof.get("name", "project"), stiffness_factor=prof.get("stiffness_factor", 1.0))
    return particle, wall, pairs["particle_wall"], profile


def _template(job: dict) -> dict:
    """``{"template": ClumpTemplate}`` for a job with ``[experiment.shape]``, else ``{}``."""
    if not job.get("shape"):
        return {}
    from demcal.particles.seed_shape import template_from_shape

    return {"template": template_from_shape(job["shape"])}


def run_drop(job: dict):
    """Runner of the ``drop`` kind: :func:`demcal.experiments.drop.run` (a sphere onto the plate)."""
    from demcal.experiments import drop

    particle, wall, pw, profile = _single(job)
    return drop.run(particle, wall, particle_wall=pw, params=drop.Drop(**job.get("settings", {})),
                    profile=profile, seed=int(job["seed"]), threads=job.get("threads", 1), **_template(job))


def run_incline_slide(job: dict):
    """Runner of the ``incline_slide`` kind: :func:`demcal.experiments.incline.run_slide`.

    The rolling lock of the slide needs a rolling law that holds still: with
    ``rolling_model = "standard"`` (type A) a sphere creeps and slips early
    (benchmarks/README.md: 16.04 deg against 16.70 deg); use "standard_limited" or "epsd".
    """
    from demcal.experiments import incline

    particle, wall, pw, profile = _single(job)
    return incline.run_slide(particle, wall, particle_wall=pw,
                             params=incline.InclineSlide(**job.get("settings", {})), profile=profile,
                             rolling_model=job.get("rolling_model"), seed=int(job["seed"]),
                             threads=job.get("threads", 1), **_template(job))


def run_incline_rollout(job: dict):
    """Runner of the ``incline_rollout`` kind: :func:`demcal.experiments.incline.run_rollout`."""
    from demcal.experiments import incline

    particle, wall, pw, profile = _single(job)
    if job.get("shape"):  # a multi-sphere seed: the seed-powder roll-out with the wall as the "powder" face
        from demcal.experiments import seed_powder

        st = dict(job.get("settings", {}))
        keep = {k: st[k] for k in ("ramp_length", "ramp_angle", "flat_length", "width", "rest_speed", "time_max")
                if k in st}
        return seed_powder.run_layer_rollout(particle, wall, wall, seed_powder=pw, powder_wall=pw, seed_wall=pw,
                                             params=seed_powder.LayerRollout(layer="plate", **keep),
                                             profile=profile, rolling_model=job.get("rolling_model", "standard"),
                                             seed=int(job["seed"]), threads=job.get("threads", 1),
                                             **_template(job))
    return incline.run_rollout(particle, wall, particle_wall=pw,
                               params=incline.InclineRollout(**job.get("settings", {})), profile=profile,
                               rolling_model=job.get("rolling_model", "standard"), seed=int(job["seed"]),
                               threads=job.get("threads", 1))


def run_lifted_cylinder(job: dict):
    """Runner of the ``lifted_cylinder`` kind: :func:`demcal.experiments.lifted_cylinder.run`."""
    return _run_pile("lifted_cylinder", "LiftedCylinder", job)


def run_funnel(job: dict):
    """Runner of the ``funnel`` kind: :func:`demcal.experiments.funnel.run`."""
    return _run_pile("funnel", "Funnel", job)


def run_cell_disc(job: dict):
    """Runner of the ``cell_disc`` kind: :func:`demcal.experiments.metering.run` (rates in %)."""
    from demcal.experiments import Profile
    from demcal.experiments.metering import CellDisc, run
    from demcal.materials.params import Material

    mats, pairs = apply_parameters(job)
    particle, wall = Material(**mats["particle"]), Material(**mats["wall"])
    brush = Material(**mats["brush"]) if "brush" in mats else None
    prof = job.get("profile", {})
    profile = Profile(prof.get("name", "project"), stiffness_factor=prof.get("stiffness_factor", 1.0))
    return run(particle, wall, brush=brush, particle_particle=pairs["particle_particle"],
               particle_wall=pairs["particle_wall"], particle_brush=pairs.get("particle_brush"),
               params=CellDisc(**job.get("settings", {})), profile=profile,
               rolling_model=job.get("rolling_model", "standard"), seed=int(job["seed"]),
               threads=job.get("threads", 1), output_dir=job.get("output_dir"))


def run_seed_wheel(job: dict):
    """Runner of the ``seed_wheel`` kind: :func:`demcal.experiments.metering.wheel.run`; a part
    without its own material (hopper, wheel, board) is of ``wall`` with the ``particle_wall`` pair."""
    from demcal.experiments import Profile
    from demcal.experiments.metering import wheel
    from demcal.materials.params import Material

    mats, pairs = apply_parameters(job)
    parts = {q: Material(**(mats.get(q) or mats["wall"])) for q in ("hopper", "wheel", "board")}
    pair = {q: pairs.get(f"particle_{q}") or pairs["particle_wall"] for q in ("hopper", "wheel", "board")}
    prof = job.get("profile", {})
    profile = Profile(prof.get("name", "project"), stiffness_factor=prof.get("stiffness_factor", 1.0))
    return wheel.run(Material(**mats["particle"]), parts["hopper"], parts["wheel"], parts["board"],
                     particle_particle=pairs["particle_particle"], particle_hopper=pair["hopper"],
                     particle_wheel=pair["wheel"], particle_board=pair["board"],
                     params=wheel.SeedWheel(**job.get("settings", {})), profile=profile,
                     rolling_model=job.get("rolling_model", "standard"), seed=int(job["seed"]),
                     threads=job.get("threads", 1), output_dir=job.get("output_dir"))


def run_cad_meter(job: dict):
    """Runner of the ``cad_meter`` kind: :func:`demcal.experiments.metering.cad.run` on the job's
    ``assembly`` (parts -> file, units, material, motion); the rotor turns at ``speed_rpm``."""
    from demcal.core.errors import ConfigError
    from demcal.experiments import Profile
    from demcal.experiments.metering import cad
    from demcal.materials.params import Material

    mats, pairs = apply_parameters(job)
    asm = job.get("assembly") or {}
    settings = dict(job.get("settings", {}))
    speed = settings.pop("speed_rpm", None)
    parts = []
    for name, q in (asm.get("parts") or {}).items():
        m = q.get("material")
        if m not in mats:
            raise ConfigError(f"assembly.parts.{name}.material = {m!r} is not allowed: expected 'wall' or a "
                              "material of stages.validation.materials")
        pair = pairs.get(f"particle_{m}") or (pairs.get("particle_wall") if m == "wall" else None)
        mat = dict(mats[m], name=mats[m].get("name", m))
        rotor = name == asm.get("rotor")
        parts.append(cad.CadPart(name, q["file"], Material(**mat), pair, units=q.get("units", "m"),
                                 rpm=float(speed if rotor and speed is not None else q.get("rpm", 0.0)),
                                 axis=tuple(q.get("axis", (0, 0, 1))), axis_point=tuple(q.get("axis_point", (0, 0, 0))),
                                 velocity=tuple(q.get("velocity", (0, 0, 0)))))
    extra = {k: tuple(asm[k]) for k in ("reference_direction", "seed_box_lower", "seed_box_upper") if k in asm}
    params = cad.CadMeter(parts=tuple(parts), rotor=asm.get("rotor", "rotor"), **extra, **settings)
    prof = job.get("profile", {})
    profile = Profile(prof.get("name", "project"), stiffness_factor=prof.get("stiffness_factor", 1.0))
    return cad.run(Material(**mats["particle"]), particle_particle=pairs["particle_particle"], params=params,
                   profile=profile, rolling_model=job.get("rolling_model", "standard"), seed=int(job["seed"]),
                   threads=job.get("threads", 1), output_dir=job.get("output_dir"))


def _resolve(runner: str):
    mod, _, attr = runner.partition(":")
    if not mod or not attr:
        raise bad_value("runner", runner, "'module:function'")
    return getattr(importlib.import_module(mod), attr)


def execute_job(job: dict) -> dict:
    """Run one job and return a JSON-ready outcome; never raises for a simulation error.

    ``{"status": "done", "result": Result.to_dict(), "wall_s": ...}`` or ``{"status":
    "failed", "error": "Type: message", "traceback": ...}`` — a failing simulation is data
    for the run store, not a crash of the whole calibration.
    """
    t0 = time.perf_counter()
    try:
        if job.get("output_dir"):
            os.makedirs(job["output_dir"], exist_ok=True)
        result = _resolve(job["runner"])(job)
        out = result.to_dict() if hasattr(result, "to_dict") else dict(result)
        return {"status": "done", "result": out, "wall_s": time.perf_counter() - t0,
                "host": os.uname().nodename}
    except Exception as exc:  # noqa: BLE001 - any simulation error is recorded, not raised
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(limit=20), "wall_s": time.perf_counter() - t0,
                "host": os.uname().nodename}


# ---- pile photo: how many side views are averaged --------------------------------------------------
# A lab photographs a pile from several sides; ``silhouette_views`` renders that many views evenly over
# 180 deg and averages them (default 2: 0 and 90 deg, what every earlier result used; the project's
# key is checked as an integer >= 1 like every "count" setting).
for _name in ("funnel", "lifted_cylinder"):
    KINDS[_name] = dataclasses.replace(KINDS[_name], settings={**KINDS[_name].settings, "silhouette_views": "count"})

# ---- seed 001 (coated alfalfa): multi-sphere seeds in the piles, seed-on-powder tests --------------
# The pile kinds take [experiment.shape] (a clump fitted to the measured seed); the three
# seed-powder kinds put a seed (clump or sphere) against a layer of the (scaled) powder:
# materials particle (the seed), powder, wall; pairs particle_powder (what they calibrate),
# powder_powder, powder_wall and particle_wall (the seed on steel).
for _name in ("funnel", "lifted_cylinder", "drop", "incline_slide", "incline_rollout"):
    KINDS[_name] = dataclasses.replace(KINDS[_name], shapes=True)

_SEED_POWDER_MATERIALS = ("particle", "powder", "wall")
_LAYER_PAIRS = ("particle_powder", "powder_wall", "particle_wall")

register_experiment(ExperimentKind(
    name="powder_bed_drop",
    runner="demcal.workflow.experiments:run_powder_bed_drop",
    parameters=_material_paths(_SEED_POWDER_MATERIALS, ("particle_powder", "powder_powder", "powder_wall",
                                                         "particle_wall")),
    settings={"height": "length", "powder_diameter": "length", "powder_std": "length", "layers": "dimensionless",
              "width": "length", "seed_diameter": "length", "settle_time_max": "time", "rest_speed": "speed"},
    responses={"rebound_height": "length", "restitution": "dimensionless"},
    materials=_SEED_POWDER_MATERIALS,
    interactions=("particle_powder", "powder_powder", "powder_wall", "particle_wall"),
    profile_fields={"stiffness_factor": "dimensionless"},
    params_class="demcal.experiments.seed_powder:BedDrop", shapes=True,
))

register_experiment(ExperimentKind(
    name="powder_incline_slide",
    runner="demcal.workflow.experiments:run_powder_incline_slide",
    parameters=_material_paths(_SEED_POWDER_MATERIALS, _LAYER_PAIRS),
    # tilt_rate: deg/s as a plain number (the unit table has no rate)
    settings={"count": "count", "powder_diameter": "length", "powder_std": "length", "seed_diameter": "length",
              "start_angle": "angle", "max_angle": "angle", "slip_distance": "length", "settle_time": "time",
              "tilt_rate": "dimensionless", "orientation": "text", "layer": "text"},
    responses={"sliding_angle_deg": "angle", "static_friction": "dimensionless"},
    materials=_SEED_POWDER_MATERIALS, interactions=_LAYER_PAIRS,
    profile_fields={"stiffness_factor": "dimensionless"},
    params_class="demcal.experiments.seed_powder:LayerSlide", shapes=True,
))

register_experiment(ExperimentKind(
    name="powder_rollout",
    runner="demcal.workflow.experiments:run_powder_rollout",
    parameters=_material_paths(_SEED_POWDER_MATERIALS, _LAYER_PAIRS),
    settings={"ramp_length": "length", "ramp_angle": "angle", "flat_length": "length", "width": "length",
              "powder_diameter": "length", "powder_std": "length", "seed_diameter": "length",
              "tile_length": "length", "rest_speed": "speed", "time_max": "time", "layer": "text"},
    responses={"roll_distance_m": "length"},
    materials=_SEED_POWDER_MATERIALS, interactions=_LAYER_PAIRS,
    profile_fields={"stiffness_factor": "dimensionless"},
    params_class="demcal.experiments.seed_powder:LayerRollout", shapes=True,
))


def _seed_powder_job(job: dict) -> dict:
    """Materials, pairs, profile and template of a seed-powder job, as keyword arguments."""
    from demcal.experiments import Profile
    from demcal.materials.params import Material
    from demcal.particles.seed_shape import template_from_shape

    mats, pairs = apply_parameters(job)
    prof = job.get("profile", {})
    return {"seed_material": Material(**mats["particle"]), "powder": Material(**mats["powder"]),
            "wall": Material(**mats["wall"]), "seed_powder": pairs["particle_powder"],
            "powder_wall": pairs["powder_wall"], "seed_wall": pairs["particle_wall"],
            "profile": Profile(prof.get("name", "project"), stiffness_factor=prof.get("stiffness_factor", 1.0)),
            "template": template_from_shape(job.get("shape")), "seed": int(job["seed"]),
            "threads": job.get("threads", 1)}, pairs


def run_powder_bed_drop(job: dict):
    """Runner of ``powder_bed_drop``: :func:`demcal.experiments.seed_powder.run_bed_drop`."""
    from demcal.experiments import seed_powder

    kw, pairs = _seed_powder_job(job)
    return seed_powder.run_bed_drop(**kw, powder_powder=pairs["powder_powder"],
                                    params=seed_powder.BedDrop(**job.get("settings", {})),
                                    rolling_model=job.get("rolling_model", "standard"))


def run_powder_incline_slide(job: dict):
    """Runner of ``powder_incline_slide``: :func:`demcal.experiments.seed_powder.run_layer_slide`
    (rolling model "epsd" unless the project names another: the standard torque lets resting bodies creep)."""
    from demcal.experiments import seed_powder

    kw, _ = _seed_powder_job(job)
    model = job.get("rolling_model", "standard")
    return seed_powder.run_layer_slide(**kw, params=seed_powder.LayerSlide(**job.get("settings", {})),
                                       rolling_model="epsd" if model == "standard" else model)


def run_powder_rollout(job: dict):
    """Runner of ``powder_rollout``: :func:`demcal.experiments.seed_powder.run_layer_rollout`."""
    from demcal.experiments import seed_powder

    kw, _ = _seed_powder_job(job)
    return seed_powder.run_layer_rollout(**kw, params=seed_powder.LayerRollout(**job.get("settings", {})),
                                         rolling_model=job.get("rolling_model", "standard"))


# the any-simulator kinds (python:package.module:function, command: ...) register themselves
from demcal.workflow import simulators as _simulators  # noqa: E402, F401
