"""The paper's parameter studies (section 4, Figures 4-6) and custom sweeps as families of variants.

A :class:`Study` is a list of :class:`Variant` s, each a set of dotted-key overrides (the keys of
``--set``, :mod:`ersfd_rig.physics.parameters`) applied on top of the base rig (Table 1 unless
``--config``/``--set`` change it). Values follow the paper's captions and text where it gives
them; the rest are choices, listed in :attr:`Study.choices` and printed with the results.

The non-dimensional groups (eq. 21) are varied through the physical keys that define them:
``B = mu R L^3 / (m c^3 omega_0)`` through ``damper.viscosity`` (mu) and ``U = delta / (m c)``
through ``unbalance.delta``, with the other keys of the base rig held.

Each variant's speeds span ``omega_1_range`` times its own first critical speed w1 (the
supports of Fig. 6 move w1 by a factor up to 4), so Omega_1 = w / w1 of the variant itself.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import yaml

from ersfd_rig.physics.parameters import ParameterError, RigParameters

DEFAULT_OMEGA_1_RANGE = (0.8, 1.2)
FIG5D_DYNAMIC = "dynamic ring"   # fig5d's group of dynamic-ring variants (the paper's model: group "")
MAX_VARIANTS = 100_000


@dataclass(frozen=True)
class Variant:
    """One rig of a study: ``label`` (legend text), ``overrides`` (dotted key -> value [SI]),
    ``group`` (a sub-family: the fig. 4 mapping, the fig. 6b family; "" if none) and ``value``:
    the number the study varies (for trends; None if not one number)."""

    label: str
    overrides: dict
    group: str = ""
    value: float | None = None

    def to_dict(self) -> dict:
        return dict(label=self.label, overrides=dict(self.overrides), group=self.group, value=self.value)


@dataclass(frozen=True)
class ZetaSearch:
    """Fig. 4: the support damping zeta1 [-] at which the ERSFD peak is ``target`` times the SFD
    peak under one mapping (the SFD and ERSFD overrides), searched in ``bracket``."""

    mapping: str
    sfd: dict
    ersfd: dict
    target: float = 0.9
    bracket: tuple = (0.0005, 0.1)

    def to_dict(self) -> dict:
        return dict(mapping=self.mapping, sfd=dict(self.sfd), ersfd=dict(self.ersfd), target=self.target,
                    bracket=list(self.bracket))


@dataclass(frozen=True)
class Study:
    """A family of variants. ``figure``: the paper's figure; ``claim``: its claim in one line;
    ``choices``: what the rig chose where the paper is silent; ``varied``: the key(s) varied."""

    name: str
    figure: str
    title: str
    claim: str
    variants: tuple
    varied: str
    choices: tuple = ()
    omega_1_range: tuple = DEFAULT_OMEGA_1_RANGE
    searches: tuple = field(default=())

    def to_dict(self) -> dict:
        return dict(name=self.name, figure=self.figure, title=self.title, claim=self.claim, varied=self.varied,
                    choices=list(self.choices), omega_1_range=list(self.omega_1_range),
                    variants=[v.to_dict() for v in self.variants], searches=[s.to_dict() for s in self.searches])


def _omega_0(p: RigParameters) -> float:
    """omega_0 = sqrt(sum k_i / m) [rad/s] (eq. 21)."""
    return math.sqrt(sum(p.supports.stiffness) / p.rotor.mass)


def viscosity_for_B(p: RigParameters, B: float) -> float:
    """mu [Pa s] giving the damper-bearing parameter B = mu R L^3 / (m c^3 omega_0) (eq. 21)."""
    d = p.damper
    return B * p.rotor.mass * d.clearance ** 3 * _omega_0(p) / (d.radius * d.length ** 3)


def B_of(p: RigParameters) -> float:
    d = p.damper
    return d.viscosity * d.radius * d.length ** 3 / (p.rotor.mass * d.clearance ** 3 * _omega_0(p))


# --- the paper's studies ------------------------------------------------------------------------

def _fig4(base: RigParameters) -> Study:
    c, h00 = base.damper.clearance, base.damper.boss_height
    mappings = (
        ("A", f"SFD clearance c + h00 = {1e3 * (c + h00):.3f} mm (no ring: the boss gap is film) "
              f"against ERSFD c = {1e3 * c:.3f} mm (reduced ring, the paper's numerics)",
         {"damper.type": "sfd", "damper.clearance": c + h00}, {"damper.type": "ersfd", "damper.ring_state": "reduced"}),
        ("B", f"SFD clearance c = {1e3 * c:.3f} mm against ERSFD with the casing holding the ring: only "
              f"the inner film c - h00 = {1e3 * (c - h00):.3f} mm squeezes (ring_state outer_bosses)",
         {"damper.type": "sfd"}, {"damper.type": "ersfd", "damper.ring_state": "outer_bosses"}),
        ("C", f"SFD clearance c = {1e3 * c:.3f} mm against ERSFD with a floating ring: inner film "
              f"c - h00 and outer film h00 in series (ring_state auto)",
         {"damper.type": "sfd"}, {"damper.type": "ersfd", "damper.ring_state": "auto"}),
    )
    variants, searches = [], []
    for name, text, sfd, ersfd in mappings:
        variants.append(Variant(f"{name}: SFD", sfd, group=name))
        variants.append(Variant(f"{name}: ERSFD", ersfd, group=name))
        searches.append(ZetaSearch(name, sfd, ersfd))
    return Study(
        name="fig4", figure="Figure 4", title="SFD against ERSFD",
        claim="the maximum amplitude of the ERSFD at the peak is reduced by 10 % compared with that of the SFD",
        variants=tuple(variants), varied="damper.type, damper.clearance, damper.ring_state",
        choices=tuple(f"mapping {n}: {t}" for n, t, _, _ in mappings) + (
            "the paper gives one parameter set for both dampers; each mapping turns Table 1 into an SFD "
            "and an ERSFD; zeta1 (support damping, not in the paper) is searched for a 10 % lower ERSFD peak",),
        omega_1_range=(0.7, 1.3), searches=tuple(searches))


def _fig5a(base: RigParameters) -> Study:
    Bs = (B_of(base), 0.01, 0.02, 0.04, 0.06, 0.08, 0.0963)
    variants = tuple(Variant(f"B = {B:.4g} (mu = {viscosity_for_B(base, B):.3g} Pa s)",
                             {"damper.viscosity": viscosity_for_B(base, B)}, value=B) for B in Bs)
    return Study(
        name="fig5a", figure="Figure 5(a)", title="damper-bearing parameter B, U = 0.018",
        claim="the maximum amplitude gradually decreases with increasing B (and increases again at B = 0.0963)",
        variants=variants, varied="damper.viscosity (B = mu R L^3/(m c^3 omega_0))",
        choices=(f"B through damper.viscosity at Table 1's c, R, L, m; B = {Bs[0]:.5f} is Table 1; "
                 "0.04-0.0963 from the text; U = delta/(m c) = 0.01814 (Table 1)",))


def _fig5b(base: RigParameters) -> Study:
    mu = viscosity_for_B(base, 0.0036)
    m, c = base.rotor.mass, base.damper.clearance
    Us = (2e-4, 6e-4, 0.005, 0.01, 0.018, 0.03)
    variants = tuple(Variant(f"U = {U:.4g} (delta = {U * m * c:.3g} kg m)",
                             {"unbalance.delta": U * m * c, "damper.viscosity": mu}, value=U) for U in Us)
    return Study(
        name="fig5b", figure="Figure 5(b)", title="unbalance parameter U, B = 0.0036",
        claim="the maximum amplitude increases with an increase in U",
        variants=variants, varied="unbalance.delta (U = delta/(m c))",
        choices=(f"U through unbalance.delta; B = 0.0036 as the caption says (damper.viscosity = {mu:.4g} "
                 "Pa s; Table 1 gives B = 0.00279); U = 2e-4 and 6e-4 from the text, the rest chosen",))


def _fig5c(base: RigParameters) -> Study:
    deltas = np.round(np.arange(2.0e-3, 5.0e-3 + 1e-9, 0.5e-3), 12)
    variants = tuple(Variant(f"delta = {d:.2g} kg m", {"unbalance.delta": float(d)}, value=float(d))
                     for d in deltas)
    return Study(
        name="fig5c", figure="Figure 5(c)", title="unbalance delta, c = 3.0e-4 m",
        claim="the amplitude increases with the unbalance, and the speed of the maximum amplitude increases",
        variants=variants, varied="unbalance.delta", omega_1_range=(0.9, 1.1),
        choices=("delta = 2.0e-3 .. 5.0e-3 kg m in steps of 0.5e-3 (the caption's legend)",))


def _fig5d(base: RigParameters) -> Study:
    cs = (3.5e-4, 3.0e-4, 2.5e-4, 2.0e-4, 1.5e-4, 1.0e-4, 0.5e-4, 0.35e-4)
    h00 = base.damper.boss_height
    variants = tuple(Variant(f"c = {c:.3g} m", {"damper.clearance": c, "damper.ring_state": "auto"}, value=c)
                     for c in cs)
    variants += tuple(Variant(f"dynamic ring: c = {c:.3g} m", {"damper.clearance": c, "damper.ring_state": "dynamic"},
                              group=FIG5D_DYNAMIC, value=c) for c in cs if c > h00)
    return Study(
        name="fig5d", figure="Figure 5(d)", title="clearance c: the ring from suspension to boss contact",
        claim="with smaller oil film clearance the amplitude gradually decreases (the film force suppresses vibration)",
        variants=variants, varied="damper.clearance", omega_1_range=(0.8, 1.2),
        choices=("c = 3.5e-4 .. 0.35e-4 m as in the legend, h00 = 0.5e-4 m; ring_state auto: the inner "
                 "film c - h00 and outer film h00 in series, the clamped ring once c <= h00 (oil_film)",
                 "next to it the dynamic ring (ring_state dynamic: the massless ring between its two films "
                 "with elastic boss contacts, physics/ring.py) for every c > h00 (with c <= h00 it has no "
                 "film of its own on one side)",
                 "delta = 3.5e-3 kg m held, so U = delta/(m c) grows as c shrinks"))


def _fig5e(base: RigParameters) -> Study:
    vds = (-0.003, -0.0015, 0.0, 0.0015, 0.003)
    variants = tuple(Variant(f"v_d = {v:+.4g} m/s", {"damper.seepage_velocity": v}, value=v) for v in vds)
    return Study(
        name="fig5e", figure="Figure 5(e)", title="seepage velocity v_d, c = 3.0e-4 m, delta = 3.5e-3 kg m",
        claim="with increased flow permeability of the ring's oil film the amplitude decreases at the same speed",
        variants=variants, varied="damper.seepage_velocity",
        choices=("v_d = -3e-3 .. +3e-3 m/s (the figure's values are not legible); positive v_d = outflow "
                 "through the seepage holes, lowering the film pressure (model.md's corrected eq. 10-11)",))


def _fig6a(base: RigParameters) -> Study:
    k1 = base.supports.stiffness[0]
    pairs = ((base.supports.stiffness[1], base.supports.stiffness[2]), (1e7, 9e7), (2e7, 8e7), (3e7, 7e7), (4e7, 6e7))
    variants = tuple(Variant(f"k2 = {k2:.3g}, k3 = {k3:.3g} N/m", {"supports.stiffness": [k1, float(k2), float(k3)]},
                             value=float(k2)) for k2, k3 in pairs)
    return Study(
        name="fig6a", figure="Figure 6(a)", title="support stiffness pairs (k2, k3)",
        claim="at k2 = 3e7, k3 = 7e7 N/m the amplitudes are the smallest; at (2e7, 8e7) the vibration is more complex",
        variants=variants, varied="supports.stiffness", omega_1_range=(0.7, 1.3),
        choices=("pairs with k2 + k3 = 1e8 N/m around the text's (2e7, 8e7) and (3e7, 7e7), plus Table 1's "
                 "(3e6, 6e6); k1 = 1e6 N/m held; support damping stays proportional (zeta1 = 0.02 of the "
                 "variant's first mode), so each variant's w1 is its own",))


def _fig6b(base: RigParameters) -> Study:
    r = base.rotor
    span_outer = r.l1 + r.l3
    variants = []
    for l1 in (0.18, 0.28, 0.38, 0.48):
        l3 = round(span_outer - l1, 10)
        variants.append(Variant(f"span fixed: l1 = {l1:.2f}, l3 = {l3:.2f} m", {"rotor.l1": l1, "rotor.l3": l3},
                                group="span fixed", value=l1))
    for l1 in (0.18, 0.38):
        variants.append(Variant(f"span free: l1 = {l1:.2f} m", {"rotor.l1": l1}, group="span free, l1", value=l1))
    for l3 in (0.52, 0.72):
        variants.append(Variant(f"span free: l3 = {l3:.2f} m", {"rotor.l3": l3}, group="span free, l3", value=l3))
    return Study(
        name="fig6b", figure="Figure 6(b)", title="support positions l1 and l3",
        claim="with the shaft length unchanged, the maximum amplitude decreases as the distance increases",
        variants=tuple(variants), varied="rotor.l1, rotor.l3", omega_1_range=(0.7, 1.3),
        choices=(f"span fixed: l1 + l2 + l3 = {r.l1 + r.l2 + r.l3:.2f} m with l2 = {r.l2:.2f} m held, so "
                 f"l1 + l3 = {span_outer:.2f} m (supports 1 and 3 move together); span free: l1 or l3 "
                 "alone changes the span; Table 1 (l1 = 0.28, l3 = 0.62 m) is in the fixed family",))


PAPER_STUDIES = {"fig4": _fig4, "fig5a": _fig5a, "fig5b": _fig5b, "fig5c": _fig5c, "fig5d": _fig5d,
                 "fig5e": _fig5e, "fig6a": _fig6a, "fig6b": _fig6b}
STUDY_NAMES = tuple(PAPER_STUDIES) + ("custom",)


def paper_study(name: str, base: RigParameters) -> Study:
    """The study ``name`` (fig4, fig5a-e, fig6a-b) on the base rig."""
    if name not in PAPER_STUDIES:
        raise ParameterError(f"unknown study {name!r}; known studies: {', '.join(STUDY_NAMES)}, all")
    return PAPER_STUDIES[name](base)


# --- custom sweeps --------------------------------------------------------------------------------

def parse_values(key: str, text: str) -> list:
    """``a:b:n`` (n values from a to b, linspace) or ``v1,v2,...`` (YAML values) -> list."""
    text = text.strip()
    where = f"--vary {key}={text}"
    if ":" in text and not text.startswith("["):
        parts = text.split(":")
        if len(parts) != 3:
            raise ParameterError(f"{where}: a range is START:STOP:COUNT, e.g. 0.005:0.05:10")
        try:
            a, b, n = float(parts[0]), float(parts[1]), float(parts[2])
        except ValueError:
            raise ParameterError(f"{where}: START, STOP and COUNT must be numbers") from None
        if not (math.isfinite(a) and math.isfinite(b)) or n != int(n):
            raise ParameterError(f"{where}: START, STOP must be finite and COUNT a whole number")
        if n < 1:
            raise ParameterError(f"{where}: the range is empty (COUNT = {int(n)}); allowed: COUNT >= 1")
        return [float(v) for v in np.linspace(a, b, int(n))]
    items = [s for s in text.split(",") if s.strip()] if not text.startswith("[") else [text]
    if not items:
        raise ParameterError(f"{where}: the list of values is empty")
    values = []
    for s in items:
        try:
            value = yaml.safe_load(s)
        except yaml.YAMLError:
            raise ParameterError(f"{where}: {s!r} is not a value") from None
        if isinstance(value, str):   # YAML 1.1 reads 1e-3 (no dot) as text: take numeric text as a number
            try:
                value = float(value)
            except ValueError:
                pass
        values.append(value)
    return values


def custom_study(base: RigParameters, vary: list[str], zipped: bool = False) -> Study:
    """``--vary KEY=VALUES`` (repeatable) as a grid (every combination) or zipped (equal lengths)."""
    if not vary:
        raise ParameterError("study custom needs at least one --vary KEY=VALUES, e.g. --vary supports.zeta1=0.005:0.05:10")
    axes = []
    for item in vary:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"--vary {item!r}: expected KEY=VALUES, e.g. damper.clearance=2e-4,3e-4")
        values = parse_values(key, text)
        base.replace(**{key: values[0]})   # an unknown key fails here, before any work
        axes.append((key, values))
    if zipped:
        lengths = {len(v) for _, v in axes}
        if len(lengths) != 1:
            raise ParameterError(f"--zip needs lists of equal length, got {', '.join(f'{k}: {len(v)}' for k, v in axes)}")
        combos = list(zip(*(v for _, v in axes)))
    else:
        count = math.prod(len(v) for _, v in axes)
        if count > MAX_VARIANTS:
            raise ParameterError(f"--vary grid has {count} variants; allowed: at most {MAX_VARIANTS}")
        combos = list(itertools.product(*(v for _, v in axes)))
    keys = [k for k, _ in axes]
    variants = tuple(
        Variant(", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in zip(keys, combo)),
                dict(zip(keys, combo)),
                value=float(combo[0]) if isinstance(combo[0], (int, float)) and not isinstance(combo[0], bool) else None)
        for combo in combos)
    return Study(name="custom", figure="", title="custom sweep of " + ", ".join(keys), claim="",
                 variants=variants, varied=", ".join(keys),
                 choices=("zipped" if zipped else "grid (every combination)",))
