"""The project file: TOML -> validated, frozen :class:`Project` (pydantic underneath).

This is the only place where a dictionary becomes typed configuration (architecture §9.5).
Every mistake is a :class:`~demcal.core.errors.ConfigError` naming the dotted key path, the
value and what is allowed: an unknown key, a value in the wrong unit, a range with
``low >= high``, a factor whose ``path`` is not a parameter of the experiment.

Values that cannot be right stop here too, named by their key: the ``[materials.*]`` and
``[interactions.*]`` keys are the parameter schema's fields (``demcal.materials.schema``),
checked against their physical bounds and design ranges (fixed values and factor ranges
alike); a length needs a unit (``inner_diameter = 19`` is refused, ``"19 mm"`` is meant);
counts are integers >= 1; the experiment's own settings record (inner diameter below outer,
...) and the run profile are built once at load time so their checks speak in TOML keys.

A ``[profiles.<name>]`` table holds overrides deep-merged into the file before validation;
``load(path, profile="quick")`` applies one (``demcal calibrate --quick``).

>>> import pathlib, tempfile
>>> p = pathlib.Path(tempfile.mkdtemp()) / "p.toml"
>>> _ = p.write_text('[project]\\nname = "x"\\n[parameters.A]\\npath = "bogus.field"\\n'
...                  'low = 0\\nhigh = 1\\n')
>>> try:
...     load(p)
... except ConfigError as e:
...     print(str(e).splitlines()[1][:51])
  parameters.A.path = 'bogus.field' is not allowed:
"""

from __future__ import annotations

import copy
import tomllib
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, create_model, model_validator

from demcal.core.errors import ConfigError
from demcal.materials import schema
from demcal.workflow.experiments import KINDS
from demcal.workflow.sweep import SweepStage
from demcal.workflow.units import parse_quantity
from demcal.workflow.validation import ValidationStage

__all__ = ["ConfirmationStage", "ExperimentConfig", "OptimisationStage", "Parameter", "Project",
           "ResponseSurfaceStage", "ScreeningStage", "SteepestStage", "Target", "load"]


def _q(dim: str):
    return BeforeValidator(lambda v: parse_quantity(v, dim))


Density = Annotated[float, _q("density")]
Pressure = Annotated[float, _q("pressure")]
Plain = Annotated[float, _q("dimensionless")]


class _KeyError(ValueError):
    """A check that knows its own key path (raised inside validators, caught in load).

    ``allowed`` completes "expected ..."; ``reason`` instead replaces the whole tail (a
    sentence of its own, e.g. "a length needs a unit (e.g. '19 mm')").
    """

    def __init__(self, loc: str, value, allowed: str = "", *, reason: str = ""):
        super().__init__(f"{loc} = {value!r} is not allowed: " + (reason or f"expected {allowed}"))


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ProjectInfo(_Strict):
    name: str
    seed: int = Field(0, ge=0)
    on_failure: Literal["continue", "stop"] = "continue"
    workers: int | None = Field(None, ge=1)
    description: str = ""


def _schema_fields(fields) -> dict:
    """Optional pydantic fields, one per schema field, each parsed in its own dimension."""
    return {f.name: (Annotated[float, _q(f.dimension)] | None, None) for f in fields}


# The material and pair tables of a project file are the parameter schema's fields
# (demcal.materials.schema): a new pair field there is a new key here.
MaterialConfig = create_model(
    "MaterialConfig", __base__=_Strict, __module__=__name__,
    __doc__="Inline values (SI or with units) or ``card`` = a material card path (relative to the file).",
    name=(str | None, None), card=(str | None, None), **_schema_fields(schema.MATERIAL_FIELDS))

InteractionConfig = create_model(
    "InteractionConfig", __base__=_Strict, __module__=__name__,
    __doc__="Pair values; ``from_card`` = a surface name in the particle's card fills the measured ones.",
    from_card=(str | None, None), **_schema_fields(schema.PAIR_FIELDS))


class ExperimentConfig(_Strict):
    kind: str
    rolling_model: str = "standard"  # a name of the engine's rolling-model registry
    params: dict[str, Any] = {}
    profile: dict[str, Any] = {}
    shape: dict[str, Any] = {}  # multi-sphere particles fitted to measured L x W x T (particles.seed_shape)

    @model_validator(mode="after")
    def _known(self):
        from demcal.engine.kernels.rolling import ROLLING

        if self.kind not in KINDS:
            raise _KeyError("experiment.kind", self.kind, f"one of {', '.join(sorted(KINDS))}")
        if self.rolling_model not in ROLLING:
            raise _KeyError("experiment.rolling_model", self.rolling_model, f"one of {', '.join(sorted(ROLLING))}")
        return self


class Parameter(_Strict):
    """A factor: ``path`` into the experiment's parameters, range in its unit, optional hold value."""

    path: str
    low: Any
    high: Any
    hold: Any = None
    label: str = ""


class Target(_Strict):
    """A measured response the calibration must reproduce (``value`` +- ``sd``)."""

    value: Any
    sd: Any = None
    n: int | None = Field(None, ge=1)
    source: str = ""


class _Stage(_Strict):
    enabled: bool = True


class ScreeningStage(_Stage):
    enabled: bool = False
    factors: list[str] | None = None
    n_runs: int | None = None
    centre_points: int = Field(1, ge=0)
    alpha: float = Field(0.05, gt=0, lt=1)
    min_factors: int = Field(2, ge=1)
    max_factors: int | None = Field(None, ge=1)


class SteepestStage(_Stage):
    enabled: bool = False
    factors: list[str] | None = None
    steps: int = Field(5, ge=2, le=20)
    key_step: float = Field(0.5, gt=0)
    start: dict[str, float] | None = None
    step: dict[str, float] | None = None
    levels: Literal["factorial", "axial"] = "factorial"


class ResponseSurfaceStage(_Stage):
    design: Literal["box-behnken", "central-composite"] = "box-behnken"
    factors: list[str] | None = None
    ranges: dict[str, tuple[float, float]] | None = None
    centre_points: int | None = Field(None, ge=0)
    ccd_kind: Literal["rotatable", "face-centred", "inscribed"] = "rotatable"
    levels: Literal["factorial", "axial"] = "factorial"
    model: Literal["linear", "2fi", "quadratic"] = "quadratic"
    reduce: Literal["none", "backward"] = "none"
    alpha: float = Field(0.05, gt=0, lt=1)
    # every design point run this many times (new seeds): noisy responses (piles) need more than one
    # pass before a surface can place an optimum; replicates add pure error, as in Design-Expert
    replicates: int = Field(1, ge=1, le=10)


class OptimisationStage(_Stage):
    fixed: dict[str, float] = {}
    n_starts: int = Field(40, ge=1)
    n_solutions: int = Field(5, ge=1)
    settings: dict[str, float] | None = None  # an optimum given by hand (stage skipped)


class ConfirmationStage(_Stage):
    replicates: int = Field(3, ge=1)
    tolerance_percent: float = Field(5.0, gt=0)


class Stages(_Strict):
    screening: ScreeningStage = ScreeningStage()
    steepest: SteepestStage = SteepestStage()
    response_surface: ResponseSurfaceStage = ResponseSurfaceStage()
    optimisation: OptimisationStage = OptimisationStage()
    confirmation: ConfirmationStage = ConfirmationStage()
    validation: ValidationStage = ValidationStage()  # seed meter vs bench (workflow.validation)
    sweep: SweepStage = SweepStage()  # one factor stepped, quadratic fit, inversion (workflow.sweep)


class Project(_Strict):
    """The whole validated project (values SI; angles in degrees)."""

    project: ProjectInfo
    materials: dict[str, MaterialConfig] = {}
    interactions: dict[str, InteractionConfig] = {}
    experiment: ExperimentConfig = ExperimentConfig(kind="lifted_cylinder")
    parameters: dict[str, Parameter] = {}
    targets: dict[str, Target] = {}
    stages: Stages = Stages()
    profiles: dict[str, dict[str, Any]] = {}
    strategy: dict[str, Any] = {}  # [strategy]: checked by demcal.workflow.strategies
    path: str = ""  # the project file (set by load)
    profile_name: str = ""

    @property
    def folder(self) -> Path:
        return Path(self.path).parent

    @property
    def kind(self):
        return KINDS[self.experiment.kind]

    @model_validator(mode="after")
    def _check(self):
        _check_project(self)
        return self


def _check_project(p: Project) -> None:
    kind = p.kind
    # settings and profile keys of the chosen experiment, converted to SI in place
    for sec, fields in (("params", kind.settings), ("profile", kind.profile_fields)):
        raw = getattr(p.experiment, sec)
        for k, v in raw.items():
            if k not in fields:
                raise _KeyError(f"experiment.{sec}.{k}", v, f"one of the keys {sorted(fields)}")
            if fields[k] == "text":  # a choice: the experiment's own record checks it (below)
                if not isinstance(v, str):
                    raise _KeyError(f"experiment.{sec}.{k}", v, "a text (a quoted choice)")
                continue
            if v is None or fields[k] == "count":
                if v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < 1):
                    raise _KeyError(f"experiment.{sec}.{k}", v, "an integer >= 1")
                continue
            raw[k] = _conv(v, fields[k], f"experiment.{sec}.{k}")
    _check_shape(p)
    _check_experiment_values(p)
    _check_fixed_values(p)
    allowed = kind.parameters
    for name, par in p.parameters.items():
        where = f"parameters.{name}"
        if par.path not in allowed:
            raise _KeyError(f"{where}.path", par.path, f"a parameter of the {kind.name} experiment: "
                            + ", ".join(sorted(allowed)))
        dim = allowed[par.path]
        lo, hi = _conv(par.low, dim, f"{where}.low"), _conv(par.high, dim, f"{where}.high")
        if not lo < hi:
            raise _KeyError(f"{where}.high", par.high, f"a value above low = {par.low!r}")
        f = _path_field(kind, par.path)
        if f is not None:
            for end, v in (("low", lo), ("high", hi)):
                if not f.in_design(v):
                    raise _KeyError(f"{where}.{end}", getattr(par, end), f"a value within the design range of "
                                    f"{par.path}: {f.describe_design()}")
        object.__setattr__(par, "low", lo)
        object.__setattr__(par, "high", hi)
        if par.hold is not None:
            hold = _conv(par.hold, dim, f"{where}.hold")
            if not lo <= hold <= hi:
                raise _KeyError(f"{where}.hold", par.hold, f"a value within the parameter's range {lo:g} ... {hi:g}")
            object.__setattr__(par, "hold", hold)
    for name, t in p.targets.items():
        if name not in kind.responses:
            raise _KeyError("targets", name, f"a response of {kind.name}: {sorted(kind.responses)}")
        dim = kind.responses[name]
        object.__setattr__(t, "value", _conv(t.value, dim, f"targets.{name}.value"))
        if t.sd is not None:
            object.__setattr__(t, "sd", _conv(t.sd, dim, f"targets.{name}.sd"))
    names = set(p.parameters)
    st = p.stages
    for sname, fl in (("screening", st.screening.factors), ("steepest", st.steepest.factors),
                      ("response_surface", st.response_surface.factors)):
        for f in fl or ():
            if f not in names:
                raise _KeyError(f"stages.{sname}.factors", f, f"one of the parameters {sorted(names)}")
    if st.sweep.enabled and st.sweep.factor not in names:
        raise _KeyError("stages.sweep.factor", st.sweep.factor, f"one of the parameters {sorted(names)}")
    for sname, d in (("steepest.start", st.steepest.start), ("steepest.step", st.steepest.step),
                     ("response_surface.ranges", st.response_surface.ranges),
                     ("optimisation.fixed", st.optimisation.fixed),
                     ("optimisation.settings", st.optimisation.settings)):
        for f in d or {}:
            if f not in names:
                raise _KeyError(f"stages.{sname}.{f}", d[f], f"a key among the parameters {sorted(names)}")
    for f, (lo, hi) in (st.response_surface.ranges or {}).items():
        if not lo < hi:
            raise _KeyError(f"stages.response_surface.ranges.{f}", [lo, hi], "[low, high] with low < high")
    for f, v in st.optimisation.fixed.items():
        par = p.parameters[f]
        if not par.low <= v <= par.high:
            raise _KeyError(f"stages.optimisation.fixed.{f}", v,
                            f"a value within the range of parameter {f}: {par.low:g} ... {par.high:g}")
    for f, (lo, hi) in (st.response_surface.ranges or {}).items():
        fld = _path_field(kind, p.parameters[f].path)
        for v in (lo, hi):
            if fld is not None and not fld.in_design(v):
                raise _KeyError(f"stages.response_surface.ranges.{f}", [lo, hi], f"a range within the design "
                                f"range of {p.parameters[f].path}: {fld.describe_design()}")
    if (st.steepest.start is None) != (st.steepest.step is None):
        raise _KeyError("stages.steepest.start", st.steepest.start, "start and step given together")
    if not st.response_surface.enabled and st.optimisation.enabled and st.optimisation.settings is None:
        raise _KeyError("stages.optimisation.settings", None,
                        "an optimum given by hand when stages.response_surface is disabled")
    needs_target = st.screening.enabled or st.steepest.enabled or st.optimisation.enabled
    if needs_target and not p.targets:
        raise _KeyError("targets", {}, "at least one measured target (e.g. [targets.angle_deg])")
    for mname in kind.materials:
        if mname not in p.materials:
            raise _KeyError("materials", sorted(p.materials), f"a [materials.{mname}] table")
    for iname in kind.interactions:
        if iname not in p.interactions:
            raise _KeyError("interactions", sorted(p.interactions), f"an [interactions.{iname}] table")
    from demcal.workflow.strategies import strategy_problems  # its own module checks [strategy]

    for loc, value, allowed in strategy_problems(p)[:1]:
        raise _KeyError(loc, value, allowed)


class _Said(_KeyError):
    """A message already written in full (an experiment's own check, re-keyed to the file)."""

    def __init__(self, text: str):
        ValueError.__init__(self, text)


def _path_field(kind, path: str):
    """The schema field a parameter path such as ``particle_wall.rolling_friction`` sets, if any."""
    head, _, leaf = path.partition(".")
    if head in kind.interactions:
        return schema.PAIR.get(leaf)
    if head in kind.materials:
        return schema.MATERIAL.get(leaf)
    return None


def _shown(f, v: float):
    """A value as the message shows it: the number, with its SI unit where it has one."""
    return v if f.unit == "1" else f"{v:g} {f.unit}"


def _check_fixed_values(p: Project) -> None:
    """Every material and pair value given in the file: physical bounds, then the design range.

    A value inside the physics but outside the design range (a friction of 1.5, a Young's
    modulus of 5 Pa from a forgotten unit) is refused too: it is almost always a typo, and
    it would fail, or mislead, only after the runs.
    """
    for sec, configs, fields in (("materials", p.materials, schema.MATERIAL_FIELDS),
                                 ("interactions", p.interactions, schema.PAIR_FIELDS)):
        for name, cfg in configs.items():
            for f in fields:
                v = getattr(cfg, f.name)
                if v is None:
                    continue
                where = f"{sec}.{name}.{f.name}"
                if not f.in_allowed(v):
                    raise _KeyError(where, _shown(f, v), f.describe_allowed())
                if not f.in_design(v):
                    raise _KeyError(where, _shown(f, v), f"a value within the design range {f.describe_design()} "
                                    f"(outside it, {f.doc} is almost surely a typo or a unit slip)")


def _check_shape(p: Project) -> None:
    """``[experiment.shape]``: the measured seed (L >= W >= T with units, spheres, outline, bend),
    converted to SI in place and checked as the template fit would check it."""
    from demcal.particles.seed_shape import ARRANGEMENTS, OUTLINES, SHAPE_KEYS, check_seed

    raw = p.experiment.shape
    if not raw:
        return
    if not getattr(p.kind, "shapes", False):
        from demcal.workflow.experiments import KINDS as _K

        ok = sorted(n for n, k in dict.items(_K) if getattr(k, "shapes", False))
        raise _KeyError("experiment.shape", dict(raw), f"no shape for the {p.kind.name} experiment (spheres "
                        f"only); multi-sphere particles run in: {', '.join(ok)}")
    for k, v in raw.items():
        where = f"experiment.shape.{k}"
        if k not in SHAPE_KEYS:
            raise _KeyError(where, v, f"one of the keys {sorted(SHAPE_KEYS)}")
        dim = SHAPE_KEYS[k]
        if dim == "count":
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise _KeyError(where, v, "an integer >= 1")
        elif dim == "text":
            allowed = ARRANGEMENTS if k == "arrangement" else OUTLINES
            if v not in allowed:
                raise _KeyError(where, v, f"one of {', '.join(repr(o) for o in allowed)}")
        else:
            raw[k] = _conv(v, dim, where)
    for k in ("length", "width", "thickness"):
        if k not in raw:
            raise _KeyError(f"experiment.shape.{k}", None, "a length (e.g. '2.25 mm'): the shape needs "
                            "length, width and thickness")
    try:
        check_seed(raw["length"], raw["width"], raw["thickness"], raw.get("spheres", 7),
                   raw.get("outline", "ellipsoid"), raw.get("bend", 0.25), where="experiment.shape",
                   arrangement=raw.get("arrangement", "plane"))
    except ConfigError as exc:
        raise _Said(str(exc)) from None


def _check_experiment_values(p: Project) -> None:
    """Build the experiment's own parameter record (and run profile) from the settings, so its
    cross-checks (inner diameter below outer, ...) stop the load, named by their TOML key."""
    from demcal.experiments._common import Profile

    kind = p.kind
    import dataclasses

    known = {f.name for f in dataclasses.fields(Profile)}  # a registered kind may add its own keys
    checks = [("experiment.profile.", Profile,
               {k: v for k, v in dict(p.experiment.profile, name="project").items() if k in known})]
    if kind.params_class:
        mod, _, attr = kind.params_class.partition(":")
        import importlib

        checks.append(("experiment.params.", getattr(importlib.import_module(mod), attr),
                       dict(p.experiment.params)))
    for prefix, cls, values in checks:
        try:
            cls(**values)
        except (ConfigError, TypeError) as exc:
            text = str(exc).removeprefix(f"{cls.__name__}.")
            raise _Said(prefix + text + ("" if text.split(" =")[0] in values or isinstance(exc, TypeError)
                                         else " (its default value)")) from None


def _conv(v, dim, where):
    if dim == "length" and isinstance(v, int | float) and not isinstance(v, bool):
        # a bare number would be taken as metres: "inner_diameter = 19" meant 19 mm
        raise _KeyError(where, v, reason=f"a length needs a unit (e.g. '{v:g} mm' or '{v:g} m')")
    try:
        return parse_quantity(v, dim)
    except ValueError as exc:
        raise _KeyError(where, v, str(exc)) from None


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def load(path: str | Path, *, profile: str | None = None) -> Project:
    """Read, merge ``profile`` and validate a project file.

    Raises ConfigError listing every problem with its key path, value and what is allowed.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the project file ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    if profile is not None:
        profiles = data.get("profiles", {})
        if profile not in profiles:
            raise ConfigError(f"{path}: profile = {profile!r} is not allowed: expected one of "
                              f"{sorted(profiles)} (a [profiles.<name>] table)")
        data = _deep_merge(data, profiles[profile])
    data = dict(data, path=str(path.resolve()), profile_name=profile or "")
    try:
        return Project.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{path}: invalid project file\n" + _explain(exc)) from None


def _explain(exc: ValidationError) -> str:
    lines = []
    for e in exc.errors():
        loc = ".".join(str(x) for x in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if isinstance(e.get("ctx", {}).get("error"), _KeyError):
            lines.append("  " + msg)
        elif e["type"] == "extra_forbidden":
            lines.append(f"  {loc} = {e['input']!r} is not allowed: unknown key; expected one of "
                         + ", ".join(_allowed_keys(e["loc"][:-1])))
        elif e["type"] == "missing":
            lines.append(f"  {loc} is missing: expected a value (required key)")
        else:
            lines.append(f"  {loc} = {e.get('input')!r} is not allowed: expected {_plain(e, msg)}")
    return "\n".join(lines)


# pydantic's error types in plain words (its own sentences, "Input should be ...", are not shown)
_PLAIN = {"int_type": "an integer", "int_parsing": "an integer", "int_from_float": "an integer",
          "float_type": "a number", "float_parsing": "a number", "bool_type": "true or false",
          "bool_parsing": "true or false", "string_type": "a text in quotes", "dict_type": "a table",
          "list_type": "a list [...]", "tuple_type": "a list [low, high]", "model_type": "a table",
          "model_attributes_type": "a table", "finite_number": "a finite number"}
_BOUNDS = {"greater_than": "a value > {gt}", "greater_than_equal": "a value >= {ge}",
           "less_than": "a value < {lt}", "less_than_equal": "a value <= {le}",
           "too_short": "at least {min_length} items", "too_long": "at most {max_length} items"}


def _plain(e: dict, msg: str) -> str:
    """What was expected, in a plain sentence fragment."""
    t, ctx = e["type"], e.get("ctx", {})
    if t in _PLAIN:
        return _PLAIN[t]
    if t in _BOUNDS:
        try:
            return _BOUNDS[t].format(**ctx)
        except KeyError:
            pass
    if t == "literal_error":
        return "one of " + str(ctx.get("expected", ""))
    return msg.removeprefix("Input should be ").removeprefix("Value error, ")


def _allowed_keys(loc) -> list[str]:
    """Field names of the model found at ``loc`` (walking through dict[str, Model] keys)."""
    model: Any = Project
    parts = list(loc)
    while parts:
        part = parts.pop(0)
        fields = getattr(model, "model_fields", {})
        if part not in fields:
            return []
        ann = fields[part].annotation
        model = _inner_model(ann)
        if model is None:
            return []
        if typing.get_origin(ann) is dict and parts:
            parts.pop(0)  # the free key (a parameter's or material's own name)
    hidden = {"path", "profile_name"} if model is Project else set()
    return [k for k in model.model_fields if k not in hidden]


def _inner_model(ann):
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for a in typing.get_args(ann):
        m = _inner_model(a)
        if m is not None:
            return m
    return None
