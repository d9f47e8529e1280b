import os
from pathlib import Path

from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"

# CI machines are slow and noisy: property tests check behaviour, never speed.
settings.register_profile("ci", deadline=None, max_examples=60)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
