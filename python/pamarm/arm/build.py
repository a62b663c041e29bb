"""How an arm is built: the one description behind the arm FMU, the optimizer's plant, the
co-simulation's model-based blocks and the sweeps.

An `ArmBuild` holds the keys of an arm component's `build` table (`n_sections`, `damping`,
`kinetic`, `pam_model`, `ossicles`, `buckling`, `slack`, `contact`, `pam_preset`,
`parameters`); `ArmBuild.model()` is the ArmModel every part uses, so that a plan solved on
the CasADi plant and the FMU it is played on carry the same equations. Its defaults are
the seed's physics (pamarm.arm.dynamics.SEED_PHYSICS): braids that cannot push, the
ossicle stack's axial contact, buckling tubes in sections without ossicles.
"""

from dataclasses import asdict, dataclass, fields

from ..errors import InputError, require_nonnegative
from ..units import to_si
from .description import ArmDescription, default_arm, with_ossicles
from .dynamics import DEFAULT_DAMPING, KINETIC_MODELS, SEED_PHYSICS, ArmModel
from .parameters import with_values


@dataclass(frozen=True)
class ArmBuild:
    """The seed's arm (pamarm.arm.description.default_arm) with n_sections sections.

    damping: viscous damping per PAM (N s/m); kinetic: "lumped" (seed Eq. 6.22) or
    "quadrature"; pam_model: the PAM force law (None: the description's); pam_preset: the
    PAM of every section (None: the description's; a shipped or a saved preset,
    pamarm.pam.presets.load_preset); ossicles=False
    removes the ossicle structure (Seed Sec. 5.4); buckling: PAMs of sections without
    ossicles buckle instead of pushing (pamarm.arm.buckling, Seed Sec. 5.2); slack: the
    PAM braids cannot push (pamarm.pam.actuator.actuator_force; False: the seed's law
    extrapolated past free contraction); contact: the ossicle stack's axial contact
    (pamarm.arm.ossicles: idle PAMs cannot shorten a section past the stack); parameters:
    values of the arm's physical numbers by name (pamarm.arm.parameters: `{"section[2].
    rest_length": "26cm", "section[1].damping[3]": 80}`, SI or with units), the start values
    of the arm FMU's parameters and the numbers of every model built from this build.
    """

    n_sections: int = 3
    damping: float = DEFAULT_DAMPING
    kinetic: str = "lumped"
    pam_model: str | None = None
    ossicles: bool = True
    buckling: bool = SEED_PHYSICS["buckling"]
    slack: bool = SEED_PHYSICS["slack"]
    contact: bool = SEED_PHYSICS["contact"]
    pam_preset: str | None = None
    parameters: tuple = ()

    def __post_init__(self):
        if isinstance(self.n_sections, bool) or not isinstance(self.n_sections, int) \
                or self.n_sections < 1:
            raise InputError("n_sections", self.n_sections, "an integer >= 1")
        object.__setattr__(self, "damping", require_nonnegative("damping", self.damping))
        if self.kinetic not in KINETIC_MODELS:
            raise InputError("kinetic", self.kinetic, f"one of {list(KINETIC_MODELS)}")
        if self.pam_model is not None and (not isinstance(self.pam_model, str)
                                           or not self.pam_model):
            raise InputError("pam_model", self.pam_model, "a PAM force model name")
        if self.pam_preset is not None and (not isinstance(self.pam_preset, str)
                                            or not self.pam_preset):
            raise InputError("pam_preset", self.pam_preset, "a PAM preset name")
        for name in ("ossicles", "buckling", "slack", "contact"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(name, getattr(self, name), "true or false")
        named = self.parameters
        if isinstance(named, (list, tuple)) and all(
                isinstance(item, (list, tuple)) and len(item) == 2 for item in named):
            named = dict(named)
        if not isinstance(named, dict):
            raise InputError("parameters", named, "a table of parameter values by name "
                             "(section[2].rest_length = '26cm', ...)")
        if named:   # validated and in SI: the description and presets with them build
            description = self.description()
            model = ArmModel(description, kinetic=self.kinetic, damping=self.damping)
            with_values(description, model.pams, list(model.damping), named)
        object.__setattr__(self, "parameters", tuple(sorted(
            (name, to_si(value, f"parameters.{name}")) for name, value in named.items())))

    @classmethod
    def from_keywords(cls, keywords: dict, field: str = "build") -> "ArmBuild":
        """From a component's build table (values in SI); unknown keys name `field`."""
        known = {f.name for f in fields(cls)}
        for key, value in keywords.items():
            if key not in known:
                raise InputError(f"{field}.{key}", value, f"one of the arm build keys {sorted(known)}")
        try:
            return cls(**keywords)
        except InputError as error:
            raise InputError(f"{field}.{error.field}", error.value, error.expected) from None

    def keywords(self) -> dict:
        """The build table of this arm (every key, SI values, parameters as a table)."""
        return {**asdict(self), "parameters": dict(self.parameters)}

    def description(self) -> ArmDescription:
        """The arm description: default_arm(n_sections) with the ossicles, PAM law and PAM
        preset chosen."""
        description = with_ossicles(default_arm(self.n_sections), self.ossicles)
        if self.pam_model is not None:
            description = description.replace(pam_model=self.pam_model)
        if self.pam_preset is not None:
            description = description.replace(sections=tuple(
                s.replace(pam_preset=self.pam_preset) for s in description.sections))
        return description

    def model(self, values: dict | None = None, symbols=None) -> ArmModel:
        """The arm's equations (pamarm.arm.dynamics.ArmModel, Seed Eqs. 6.22-6.31), with the
        build's parameters and then `values` (named as pamarm.arm.parameters, numbers or CasADi
        symbols) in place of the description's, presets' and damping's numbers; symbols: the
        CasADi symbols among the values (the arm FMU's tunable parameters,
        pamarm.components.arm_parameters), inputs of every Function of the model."""
        model = ArmModel(self.description(), kinetic=self.kinetic, damping=self.damping,
                         **self.physics())
        named = {**dict(self.parameters), **(values or {})}
        if not named:
            return model
        description, pams, damping = with_values(model.description, model.pams,
                                                 list(model.damping), named)
        return ArmModel(description, kinetic=self.kinetic, damping=damping, pams=pams,
                        parameters=symbols, **self.physics())

    def physics(self) -> dict:
        """The ArmModel options of this build: {"slack", "contact", "buckling"} (the keys of
        pamarm.arm.dynamics.SEED_PHYSICS)."""
        return {name: getattr(self, name) for name in SEED_PHYSICS}
