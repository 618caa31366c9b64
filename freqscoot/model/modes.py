"""Modal analysis of the linearised model: frequencies, damping, shapes, labels.

Labels come from the mode's energy distribution, not from its frequency, so a
design change that moves a mode keeps its name:

* a mode whose kinetic energy is mostly in the frame (heave + pitch) is a wheel-hop
  mode of the rigid frame on its tires: ``front_wheel`` or ``rear_wheel`` after the tire
  that stores more strain energy (paper Section 4: ≈21 Hz and ≈50/45 Hz);
* otherwise the label is the DOF that holds most kinetic energy: ``pitch`` (the
  rider's pitch on the ankle, carrying the frame's pitch: the paper's ≈4.5 Hz "rigid
  pitch mode"), ``rider_lower``, ``rider_upper``, ``hand_arm``.

Repeated labels get a suffix ``_2``, ``_3`` in order of frequency.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .assembly import LinearModel
from .response import modal_form

_DOF_LABEL = {"rider_pitch": "pitch", "rider_lower": "rider_lower", "rider_upper": "rider_upper",
              "hand": "hand_arm", "wheel_front": "front_wheel", "wheel_rear": "rear_wheel",
              "deck_plate": "deck_isolation", "grip_sleeve": "grip_isolation"}
#: Elements at the front / rear end of the frame, for labelling frame modes.
_FRONT = ("tire_front", "suspension_front")
_REAR = ("tire_rear", "suspension_rear")


@dataclass(frozen=True)
class Mode:
    """One vibration mode."""

    frequency_hz: float        #: undamped natural frequency |λ|/2π [Hz]
    damping_ratio: float       #: ζ = −Re λ / |λ| [-]
    label: str
    shape: dict                #: DOF -> complex amplitude, normalised to max |·| = 1
    kinetic_energy: dict       #: DOF -> fraction of the mode's kinetic energy [-]
    strain_energy: dict        #: element -> fraction of the mode's strain energy ``k·|b·φ|²`` [-]

    def as_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "damping_ratio": self.damping_ratio, "label": self.label}


def mode_list(model: LinearModel) -> list[Mode]:
    """Vibration modes of one model, sorted by frequency.

    Complex-conjugate pairs of ``A0`` give one mode each; overdamped (real) poles are
    not vibration modes and are left out.
    """
    mf = modal_form(model)
    lam, V = mf.eigenvalues, mf.vectors
    dofs = model.dofs
    n = len(dofs)
    masses = np.diag(model.M)
    keep = np.nonzero(lam.imag > 1e-9 * np.abs(lam))[0]
    keep = keep[np.argsort(np.abs(lam[keep]))]
    modes, seen = [], {}
    for i in keep:
        phi = V[:n, i]
        ke = masses * np.abs(phi) ** 2
        ke = ke / ke.sum()
        strain = model.element_k * np.abs(model.element_b @ phi) ** 2
        label = _label(ke, strain, model)
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            label = f"{label}_{seen[label]}"
        shape = phi / phi[np.argmax(np.abs(phi))]
        modes.append(Mode(float(np.abs(lam[i]) / (2 * np.pi)), float(-lam[i].real / np.abs(lam[i])),
                          label, dict(zip(dofs, shape)), dict(zip(dofs, ke.round(6).tolist())),
                          dict(zip(model.elements, (strain / strain.sum()).round(6).tolist()))))
    return modes


def _label(ke: np.ndarray, strain: np.ndarray, model: LinearModel) -> str:
    if ke[0] + ke[1] >= 0.5:
        names = model.elements
        front = sum(strain[i] for i, nm in enumerate(names) if nm in _FRONT)
        rear = sum(strain[i] for i, nm in enumerate(names) if nm in _REAR)
        end = "front" if front >= rear else "rear"
        return f"{end}_bounce" if f"wheel_{end}" in model.dofs else f"{end}_wheel"
    return _DOF_LABEL[model.dofs[int(np.argmax(ke[2:])) + 2]]
