"""Robot and human models, safety controllers and monitors (ch. 1, §4.4.6)."""

# --- safety (issue 7) ---
from hrc.safety.control import predicted_hand_capsules, separation_check
from hrc.safety.human import PARTS, HumanModel
from hrc.safety.robot import lrmate200id7l, lrmate200id7l_urdf

__all__ = ["HumanModel", "PARTS", "lrmate200id7l", "lrmate200id7l_urdf", "predicted_hand_capsules", "separation_check"]
# --- end safety ---
