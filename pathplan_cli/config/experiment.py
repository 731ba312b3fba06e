"""An experiment's hyper-parameters as frozen, validated pydantic models: ``Experiment`` and its
parts, the objective's constants (Eqs. 1-5, the weight field of Sect. 4.3, and the interaction
terms between robots of ``docs/model.md`` section 13), the reward (Sect. 4.1), the policy (Eq. 7)
and the learning rule (Eq. 16).

Built on the field types and the strict base of :mod:`pathplan_cli.config.models` (every bound a
constant of :mod:`pathplan_cli.config.limits`); :mod:`pathplan_cli.config` re-exports them.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_serializer, model_validator

from pathplan_cli.config import limits as lim
from pathplan_cli.config.models import Constant, Count, Length, Name, NonNeg, NonNegLength, Text, Weight, _num, _Strict

FieldCells = Annotated[int, Field(ge=1, le=lim.MAX_FIELD_CELLS, strict=True)]


class WeightField(_Strict):
    """Weights that vary over cells (``docs/model.md``, "Weight field"): ``step``, position-dependent
    weights ``b_k(x, y)`` (Sect. 4.3), the arena cut into ``nx x ny`` equal cells each with its own
    weight vector; ``robot``, a team's per-robot weights, the cell being the robot (section 13)."""

    kind: Literal["step", "robot"] = "step"
    """``step``: the weights of the cell the robot stands in (piecewise constant);
    ``robot``: robot ``i`` of a team uses row ``i`` (no ``cells``: one row per robot of the world)."""
    cells: tuple[FieldCells, FieldCells] | None = None
    """``(nx, ny)``: cells along x and along y (``step`` only)."""

    @model_validator(mode="after")
    def _cells_for_step(self) -> WeightField:
        if self.kind == "step" and self.cells is None:
            raise ValueError("`cells`: a `step` field needs its cells (nx, ny)")
        if self.kind == "robot" and self.cells is not None:
            raise ValueError("`cells`: a `robot` field has one row per robot, no cells")
        return self

    @model_serializer(mode="wrap")
    def _omit_cells(self, handler):
        data = handler(self)
        if data.get("cells") is None:
            data.pop("cells", None)
        return data


class Repulsion(_Strict):
    """Robot-robot repulsion, shaped like E_clsn (``docs/model.md``, "Several robots")."""

    weight: Weight = 1.0
    """Its initial weight ``b_rep``, learned like ``b1..b3``."""
    L_rr: Length = 10.0
    """Range [world units]: ``-g^2`` for a gap ``g`` between the discs within it, ``-L_rr^2`` beyond."""
    D_rr: Annotated[float, Field(ge=0, le=lim.MAX_CONSTANT, **_num)] = 100_000.0
    """The term where two discs touch or overlap (``g <= 0``) [world units^2]."""
    predict: bool = False
    """A variant, not in the paper: the gap is the closest approach during the step against where each other
    robot will be if it keeps its last velocity (0 once arrived), not the distance to where it is."""


class Attraction(_Strict):
    """Robot-robot attraction for keeping together (``docs/model.md``, "Several robots")."""

    weight: Weight = 1.0
    """Its initial weight ``b_att``, learned like ``b1..b3``."""
    d_0: NonNegLength = 5.0
    """Preferred distance between centres [world units]: 0 within it, ``(d - d_0)^2`` beyond."""


class Interaction(_Strict):
    """Terms between robots (Sect. 5); an absent term is no column of the objective at all."""

    repulsion: Repulsion | None = None
    attraction: Attraction | None = None


class Objective(_Strict):
    """Constants of Eq. (1)-(5)."""

    weights: tuple[Weight, Weight, Weight] = (1.0, 1.0, 1.0)
    """``(b1, b2, b3)``: weights of E_goal, E_smth, E_clsn (Eq. 1); the start of learning."""
    D_clsn: Constant = 100_000.0
    """E_clsn where ``Dist(r') = 0`` (Eq. 5) [world units^2, like E_clsn]."""
    L: Length = 15.0
    """Range of the repulsion (Eq. 5) [world units]."""
    weight_field: WeightField | None = None
    """Weights per cell of the arena, all starting at ``weights``; ``None``: the paper's global weights."""
    interaction: Interaction | None = None
    """Terms between robots, columns 4, 5 of the objective after E_clsn; ``None``: none."""

    @model_serializer(mode="wrap")
    def _omit_global(self, handler):
        # A global run's files stay as they were before weight fields and teams existed.
        data = handler(self)
        for key in ("weight_field", "interaction"):
            if data.get(key) is None:
                data.pop(key, None)
        return data

    def initial_weights(self) -> tuple[float, ...]:
        """``b = (b1, b2, b3, b_rep?, b_att?)``: one weight per column of the term matrix."""
        return (*self.weights, *(term.weight for _, term in self.interaction_terms()))

    def interaction_terms(self) -> list[tuple[str, Repulsion | Attraction]]:
        """The interaction terms present, in column order: ``("rep", ...)`` then ``("att", ...)``."""
        i = self.interaction
        if i is None:
            return []
        return [(name, term) for name, term in (("rep", i.repulsion), ("att", i.attraction)) if term is not None]


class Achievement(_Strict):
    """Trapezoid ``A(x; alpha, beta, gamma, delta)`` in [0, 10] (Sect. 4.1, Fig. 2), in the units of ``x``."""

    alpha: Constant
    """Below it, 0."""
    beta: Constant
    """From alpha, rising to 10 here."""
    gamma: Constant
    """10 up to here."""
    delta: Constant
    """Falling to 0 here, 0 beyond."""

    @model_validator(mode="after")
    def _ordered(self) -> Achievement:
        if not (self.alpha <= self.beta <= self.gamma <= self.delta):
            raise ValueError("need alpha <= beta <= gamma <= delta")
        return self


class Reward(_Strict):
    """``R = c1 * A_time(N) + c2 * A_dist(d_min)`` (Sect. 4.1)."""

    c1: NonNeg = 0.5
    """Weight of the arrival-time score."""
    c2: NonNeg = 0.5
    """Weight of the clearance score."""
    time: Achievement = Achievement(alpha=0, beta=0, gamma=20, delta=50)
    """``A_time`` over the arrival time ``N`` [steps]."""
    dist: Achievement = Achievement(alpha=0, beta=15, gamma=2000, delta=2000)
    """``A_dist`` over the path's minimum clearance ``d_min`` [world units]."""
    team: Literal["mean", "worst", "goal"] = "mean"
    """Several robots: the team's R is the mean of the robots' R, or the worst robot's; ``goal`` (a variant,
    not in the paper): 0 after any robot-robot contact, else the mean of R_i scored on obstacle clearance only."""

    @model_serializer(mode="wrap")
    def _omit_mean(self, handler):
        data = handler(self)  # a one-robot experiment's files stay as they were
        if data.get("team") == "mean":
            data.pop("team", None)
        return data


class Policy(_Strict):
    """Eq. (7)."""

    temperature: Annotated[float, Field(gt=0, le=lim.MAX_TEMPERATURE, **_num)] = 5.0
    """Boltzmann temperature ``T`` [units of E_v]; fixed, no annealing (Sect. 4.2)."""

    @field_validator("temperature")
    @classmethod
    def _not_tiny(cls, T: float) -> float:
        if T < lim.MIN_TEMPERATURE:
            raise ValueError(f"should be at least {lim.MIN_TEMPERATURE:g} (the limit; for T -> 0 plan --deterministic)")
        return T


class Learning(_Strict):
    """REINFORCE, Eq. (16) without ``E[...]`` (Sect. 3.2)."""

    epsilon: Annotated[float, Field(ge=0, le=lim.MAX_EPSILON, **_num)] = 1e-5
    """Learning rate."""
    episodes: Count = 1_000_000
    """Episodes to run."""
    seed: Annotated[int, Field(ge=0, le=lim.MAX_SEED, strict=True)] = 0
    """Seed of the run's random generator."""
    batch: Count = 1
    """Episodes per update at frozen b. 1 is the paper's online rule; >1 is a variant."""
    clip_weights: Annotated[bool, Field(strict=True)] = False
    """Variant (not in the paper): clip every b_k at 0 after each update."""
    baseline: Annotated[int, Field(ge=0, le=lim.MAX_EPISODES, strict=True)] = 0
    """Variant (not in the paper): 0 = off; N = subtract an exponential running
    mean of R with time constant N episodes (variance reduction)."""


class Experiment(_Strict):
    """Hyper-parameters of one experiment."""

    name: Name = "experiment"
    """Short name, used in titles and run directories."""
    description: Text = ""
    """Free text."""
    objective: Objective = Objective()
    policy: Policy = Policy()
    reward: Reward = Reward()
    learning: Learning = Learning()
