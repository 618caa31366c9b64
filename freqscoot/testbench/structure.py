"""The bench scooter + rider as a linear structure about its static equilibrium.

This is a second simulator, built independently of :mod:`freqscoot.model`: it shares no
assembly code and differs from it in structure.

Degrees of freedom ``q`` (x forward from the rear axle, z up)
--------------------------------------------------------------
============  ====  =================================================================
name          unit  meaning
============  ====  =================================================================
frame_heave   m     rigid frame (without wheels and flexible nodes) at its CoG x_cg
frame_pitch   rad   nose up positive: rigid point at x moves z + (x − x_cg)·θ
deck_bend     m     deck-centre node relative to the rigid frame line (deck bending)
stem_bend     m     handlebar node relative to the rigid frame line (stem bending)
wheel_front   m     front wheel on its hub joint
wheel_rear    m     rear wheel (hub motor) on its hub joint
rider_1       m     principal apparent-mass branch of the standing rider
rider_2       m     secondary branch, in parallel with the first on the feet
rider_pitch   rad   rider body pitch on the ankles (inverted pendulum: gravity destabilises)
hands         m     both hands, on the palm tissue at the grips
arms          m     forearms + half the upper arms, between wrists and shoulders
battery       m     (only with ``battery=``) the battery pack on elastomer mounts in the deck
============  ====  =================================================================

Elements (force = k·d + c·ḋ on a relative displacement d = b·q): tires (wheel to road,
nonlinear in :mod:`freqscoot.testbench.simulate`), hub joints (wheel to frame end), deck
and stem bending springs, two rider branches (each mass to the load-weighted foot
motion; the feet ride on the bent deck, shape sin), ankle (rider pitch to frame pitch),
palm (hands to handlebar node), forearm (arms to hands), shoulder (upper body at the
shoulder lever to arms). The equations ``M q̈ + C q̇ + (K + K_g) q = G f`` hold about the
static equilibrium; ``K_g = −m₁·g·h`` on rider_pitch is gravity's pendulum term.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import FreqscootError
from ..model import tire as table1

G = 9.80665  #: standard gravity [m/s²]

DOFS = ("frame_heave", "frame_pitch", "deck_bend", "stem_bend", "wheel_front", "wheel_rear",
        "rider_1", "rider_2", "rider_pitch", "hands", "arms")
#: Generalised force inputs: tire forces on the wheels, rider's internal force pair and ankle torque.
FORCES = ("tire_front", "tire_rear", "rider_push", "ankle_torque")


@dataclass(frozen=True)
class TireLaw:
    """Radial tire law ``F = K·δ^n`` for δ > 0, 0 otherwise (loss of contact) [N], δ [m]."""

    K: float          #: [N/m^n]
    n: float          #: exponent [-]
    damping: float    #: radial damping c [N·s/m], acting only in contact
    static_load: float  #: F₀ [N]
    static_deflection: float  #: δ₀ [m]

    @property
    def stiffness(self) -> float:
        """Linearised stiffness ``dF/dδ = n·F₀/δ₀`` at the static point [N/m]."""
        return self.n * self.static_load / self.static_deflection

    def force(self, delta):
        """Spring force [N] at total deflection δ [m] (0 where δ ≤ 0)."""
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        return self.K * d ** self.n


@dataclass(frozen=True)
class Structure:
    """Linear bench structure: matrices, element rows, output rows, static state."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    G: np.ndarray                 #: (n, len(FORCES)) generalised force directions
    rows: dict                    #: point name -> (n,) row b with z_point = b·q [m]
    elements: dict                #: element name -> (row b, k [N/m], c [N·s/m])
    tires: dict                   #: "front"/"rear" -> TireLaw
    geometry: dict                #: positions [m] and masses [kg] for the truth and the kinematics
    dofs: tuple = DOFS
    _modal: tuple = field(default=None, repr=False, compare=False)

    @property
    def n(self) -> int:
        return len(self.dofs)

    def state_matrices(self):
        """``A`` (2n, 2n) and the force input matrix ``B`` (2n, len(FORCES)) of ẋ = A x + B f, x = [q; q̇]."""
        n = self.n
        Minv = np.linalg.inv(self.M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.K, -Minv @ self.C]])
        B = np.vstack([np.zeros((n, self.G.shape[1])), Minv @ self.G])
        return A, B

    def modal(self):
        """Eigen-decomposition of A: (λ (2n,), V_top (n, 2n), W B (2n, n_forces)), cached."""
        if self._modal is None:
            A, B = self.state_matrices()
            lam, V = np.linalg.eig(A)
            object.__setattr__(self, "_modal", (lam, V[: self.n], np.linalg.solve(V, B)))
        return self._modal

    def displacement(self, f_hz, F):
        """DOF displacements ``Q(f) = [I 0](j2πf − A)⁻¹ B F(f)`` [m or rad] for force spectra ``F``.

        Parameters
        ----------
        f_hz : ndarray (nf,)
            Frequencies [Hz].
        F : ndarray (len(FORCES), nf), complex
            Generalised force spectra [N or N·m] (any consistent spectral scaling).

        Returns
        -------
        ndarray (n, nf), complex
        """
        lam, Vt, WB = self.modal()
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        Z = (WB @ F) / (s[None, :] - lam[:, None])
        return Vt @ Z

    def receptance(self, f_hz):
        """Receptance ``H[f, dof, force]`` [m/N] (for tests and the truth's linearised response)."""
        lam, Vt, WB = self.modal()
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return np.einsum("ik,fk,kj->fij", Vt, 1.0 / (s[:, None] - lam[None, :]), WB)

    def modes(self) -> list[dict]:
        """Vibration modes: frequency [Hz], damping ratio [-], strain-energy fractions per element."""
        lam, Vt, _ = self.modal()
        keep = np.nonzero(lam.imag > 1e-9 * np.abs(lam))[0]
        keep = keep[np.argsort(np.abs(lam[keep]))]
        out = []
        for i in keep:
            phi = Vt[:, i]
            se = {nm: k * abs(b @ phi) ** 2 for nm, (b, k, _) in self.elements.items()}
            tot = sum(se.values())
            out.append({"frequency_hz": float(abs(lam[i]) / (2 * np.pi)),
                        "damping_ratio": float(-lam[i].real / abs(lam[i])),
                        "strain_energy": {k: float(v / tot) for k, v in se.items()},
                        "shape": phi / phi[np.argmax(np.abs(phi))]})
        return out

    def mode_of(self, element: str) -> dict:
        """The mode that stores the largest fraction of its strain energy in ``element``."""
        return max(self.modes(), key=lambda m: m["strain_energy"][element])


def _tire_law(load_n: float, pressure_bar: float, factor: float, exponent: float, damping: float) -> TireLaw:
    """Power-law tire whose linearised stiffness is the paper's Table 1 value × ``factor`` at ``load_n``.

    ``δ₀ = n·F₀/k``, ``K = F₀/δ₀^n``: the law's form (power n) differs from Table 1's quadratic,
    only its slope at the static point is anchored to the measured tire.
    """
    if load_n <= 0:
        raise FreqscootError("static load", load_n, "must be > 0 N: check the positions (CoG ahead of the front axle?)")
    a1, a2 = table1.coefficients(pressure_bar)
    k = float(table1.radial_stiffness(table1.static_deflection(load_n, a1, a2), a1, a2)) * factor
    d0 = exponent * load_n / k
    return TireLaw(load_n / d0 ** exponent, exponent, damping, load_n, d0)


def build(par: dict, pressure_bar: float, *, deck_hz: float | None = None, stem_hz: float | None = None,
          deck_flex_mass_kg: float | None = None, stem_flex_mass_kg: float | None = None,
          battery: dict | None = None) -> Structure:
    """Assemble the bench structure from drawn parameters (:func:`~.parameters.draw_parameters`).

    Parameters
    ----------
    par : dict
        Bench parameters (SI).
    pressure_bar : float
        True tire pressure [bar] (anchors the tire stiffness to Table 1).
    deck_hz, stem_hz : float, optional
        Uncoupled bending frequency of the deck / stem node [Hz] (default the drawn one).
    deck_flex_mass_kg, stem_flex_mass_kg : float, optional
        Part of the node mass on the bending spring [kg] (default all of it); the rest
        stays on the rigid frame, so the total mass does not change.
    battery : dict, optional
        A battery pack on elastomer mounts, split off the rigid frame (total mass and statics
        unchanged): ``mass_kg`` [kg], ``x_m`` [m from the rear axle], ``mount_hz`` (uncoupled
        mount frequency [Hz]), ``mount_zeta`` [-]. Adds the DOF ``battery`` and the element
        ``battery_mount``. Without it the pack is part of the rigid frame.
    """
    dofs = DOFS + (("battery",) if battery else ())
    n = len(dofs)
    e = np.eye(n)
    ix = {d: i for i, d in enumerate(dofs)}
    p = par["wheelbase_m"]
    x_cg = par["frame_cg_frac"] * p
    x_d0, x_d1 = par["deck_start_m"], par["deck_end_m"]
    x_deck = 0.5 * (x_d0 + x_d1)
    x_bar = par["handlebar_x_frac"] * p
    x_rf, x_ff = par["feet_rear_m"], par["feet_front_m"]
    a_ff = par["front_foot_load_frac"]

    def rigid(x):
        return e[ix["frame_heave"]] + (x - x_cg) * e[ix["frame_pitch"]]

    def deck_shape(x):
        """First bending shape of the deck span, sin, 1 at the deck centre."""
        return np.sin(np.pi * np.clip((x - x_d0) / (x_d1 - x_d0), 0, 1))

    deck_pt = rigid(x_deck) + e[ix["deck_bend"]]
    bar_pt = rigid(x_bar) + e[ix["stem_bend"]]
    foot_r = rigid(x_rf) + deck_shape(x_rf) * e[ix["deck_bend"]]
    foot_f = rigid(x_ff) + deck_shape(x_ff) * e[ix["deck_bend"]]
    feet = a_ff * foot_f + (1 - a_ff) * foot_r

    # Masses (row, mass): M = Σ m b bᵀ.
    Mr = par["rider_mass_kg"]
    m_hands = 2 * 0.006 * Mr                          # Winter 2009 Table 4.1
    m_arms = 2 * (0.016 + 0.5 * 0.028) * Mr           # forearms + half upper arms
    m_feet = par["rider_feet_mass_frac"] * Mr
    m_body = Mr - m_hands - m_arms - m_feet
    m1 = par["rider_branch1_frac"] * m_body
    m2 = m_body - m1
    h = par["rider_cg_height_m"]
    I_rider = m1 * h ** 2                             # upper body as a point mass at its CoM height
    m_deck_node = par["deck_node_mass_kg"]
    m_bar_node = par["handlebar_node_mass_kg"]
    m_deck_flex = m_deck_node if deck_flex_mass_kg is None else min(deck_flex_mass_kg, m_deck_node)
    m_bar_flex = m_bar_node if stem_flex_mass_kg is None else min(stem_flex_mass_kg, m_bar_node)
    m_frame = par["frame_mass_kg"]
    I_frame = m_frame * par["frame_radius_of_gyration_m"] ** 2
    mass_rows = [
        (e[ix["frame_heave"]], m_frame), (e[ix["frame_pitch"]], I_frame),
        (deck_pt, m_deck_flex), (rigid(x_deck), m_deck_node - m_deck_flex),
        (bar_pt, m_bar_flex), (rigid(x_bar), m_bar_node - m_bar_flex),
        (e[ix["wheel_front"]], par["wheel_front_mass_kg"]), (e[ix["wheel_rear"]], par["wheel_rear_mass_kg"]),
        (foot_f, a_ff * m_feet), (foot_r, (1 - a_ff) * m_feet),
        (e[ix["rider_1"]], m1), (e[ix["rider_2"]], m2), (e[ix["rider_pitch"]], I_rider),
        (e[ix["hands"]], m_hands), (e[ix["arms"]], m_arms),
    ]
    M = sum(m * np.outer(b, b) for b, m in mass_rows)
    if battery:
        # The pack leaves the rigid frame (its share m_b·r rᵀ at x_b) and rides its own DOF.
        r_b, m_b = rigid(battery["x_m"]), battery["mass_kg"]
        M = M - m_b * np.outer(r_b, r_b) + m_b * np.outer(e[ix["battery"]], e[ix["battery"]])
        if np.any(np.linalg.eigvalsh(M) <= 0):
            raise FreqscootError("battery", battery, "leaves the rigid frame without positive mass/inertia: "
                                 "lighter pack or nearer the frame CoG")

    # Static loads: rigid-body statics on the two contact points (x·W moments about the rear axle).
    fh = par["handlebar_load_frac"]
    weights = [(x_cg, m_frame), (x_deck, m_deck_node), (x_bar, m_bar_node), (p, par["wheel_front_mass_kg"]),
               (0.0, par["wheel_rear_mass_kg"]), (x_ff, (1 - fh) * a_ff * Mr), (x_rf, (1 - fh) * (1 - a_ff) * Mr),
               (x_bar, fh * Mr)]
    W = sum(m for _, m in weights) * G
    load_f = sum(x * m for x, m in weights) * G / p
    load_r = W - load_f
    tires = {w: _tire_law(load, pressure_bar, par[f"tire_stiffness_factor_{w}"], par["tire_exponent"],
                          par[f"tire_damping_{w}_Ns_m"])
             for w, load in (("front", load_f), ("rear", load_r))}

    def spring(m, f_hz, zeta):
        k = m * (2 * np.pi * f_hz) ** 2
        return k, 2 * zeta * np.sqrt(k * m)

    zf = par["frame_damping_ratio"]
    k_deck, c_deck = spring(m_deck_node, par["deck_bending_hz"] if deck_hz is None else deck_hz, zf)
    k_stem, c_stem = spring(m_bar_node, par["stem_bending_hz"] if stem_hz is None else stem_hz, zf)
    kj = par["hub_joint_stiffness_N_m"]
    zj = par["hub_joint_damping_ratio"]
    k1, c1 = spring(m1, par["rider_branch1_hz"], par["rider_branch1_zeta"])
    k2, c2 = spring(m2, par["rider_branch2_hz"], par["rider_branch2_zeta"])
    k_palm, c_palm = spring(m_hands, par["grip_hz"], par["grip_zeta"])
    k_fore, c_fore = spring(m_arms, par["forearm_hz"], par["forearm_zeta"])
    shoulder = e[ix["rider_1"]] + par["shoulder_lever_m"] * e[ix["rider_pitch"]]
    elements = {
        "tire_front": (e[ix["wheel_front"]], tires["front"].stiffness, tires["front"].damping),
        "tire_rear": (e[ix["wheel_rear"]], tires["rear"].stiffness, tires["rear"].damping),
        "hub_front": (e[ix["wheel_front"]] - rigid(p), kj, 2 * zj * np.sqrt(kj * par["wheel_front_mass_kg"])),
        "hub_rear": (e[ix["wheel_rear"]] - rigid(0.0), kj, 2 * zj * np.sqrt(kj * par["wheel_rear_mass_kg"])),
        "deck_bending": (e[ix["deck_bend"]], k_deck, c_deck),
        "stem_bending": (e[ix["stem_bend"]], k_stem, c_stem),
        "rider_branch_1": (e[ix["rider_1"]] - feet, k1, c1),
        "rider_branch_2": (e[ix["rider_2"]] - feet, k2, c2),
        "ankle": (e[ix["rider_pitch"]] - e[ix["frame_pitch"]], par["ankle_stiffness_Nm_rad"],
                  par["ankle_damping_Nms_rad"]),
        "palm": (e[ix["hands"]] - bar_pt, k_palm, c_palm),
        "forearm": (e[ix["arms"]] - e[ix["hands"]], k_fore, c_fore),
        "shoulder": (shoulder - e[ix["arms"]], par["shoulder_stiffness_N_m"], par["shoulder_damping_Ns_m"]),
    }
    if battery:
        elements["battery_mount"] = (e[ix["battery"]] - rigid(battery["x_m"]),
                                     *spring(battery["mass_kg"], battery["mount_hz"], battery["mount_zeta"]))
    K = sum(k * np.outer(b, b) for b, k, _ in elements.values())
    C = sum(c * np.outer(b, b) for b, _, c in elements.values())
    K = K.copy()
    K[ix["rider_pitch"], ix["rider_pitch"]] -= m1 * G * h     # inverted pendulum on the ankles
    Gm = np.column_stack([e[ix["wheel_front"]], e[ix["wheel_rear"]],
                          e[ix["rider_1"]] - feet,            # push: rider body up, feet (deck) down
                          e[ix["rider_pitch"]] - e[ix["frame_pitch"]]])
    rows = {"front_hub": e[ix["wheel_front"]], "rear_hub": e[ix["wheel_rear"]], "deck": deck_pt,
            "handlebar": bar_pt, "frame_pitch": e[ix["frame_pitch"]]}
    geometry = {"wheelbase_m": p, "x_cg_m": x_cg, "x_deck_m": x_deck, "x_handlebar_m": x_bar,
                "x_feet_m": a_ff * x_ff + (1 - a_ff) * x_rf, "load_front_n": load_f, "load_rear_n": load_r,
                "scooter_mass_kg": m_frame + m_deck_node + m_bar_node + par["wheel_front_mass_kg"]
                + par["wheel_rear_mass_kg"], "rider_mass_kg": Mr, "hands_mass_kg": m_hands,
                "arms_mass_kg": m_arms, "rider_pitch_inertia_kgm2": I_rider,
                "scooter_cg_x_m": (m_frame * x_cg + m_deck_node * x_deck + m_bar_node * x_bar
                                   + par["wheel_front_mass_kg"] * p)
                / (m_frame + m_deck_node + m_bar_node + par["wheel_front_mass_kg"] + par["wheel_rear_mass_kg"]),
                "heights_m": {"front_hub": par["tire_radius_m"], "rear_hub": par["tire_radius_m"],
                              "deck": 0.12, "handlebar": par["handlebar_height_m"]}}
    return Structure(M, C, K, Gm, rows, elements, tires, geometry, dofs)
