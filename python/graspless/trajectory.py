"""The columns of ``Plan.trajectory``, as numpy arrays or a pandas DataFrame.

``Plan.trajectory(samples=K)`` samples a found plan K times per step (see the
README's "Trajectories"): ``phase``, ``kind``, ``s``, ``t``, the object's ``x``,
``y``, ``theta``, then per finger i ``cx_i``, ``cy_i``, ``turn_i``, ``fx_i``,
``fy_i``, ``contact_i``, and ``path_found``. This module turns the columns the
native code computes into the value returned.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional

import numpy as np


def _finish(columns: Dict[str, Any], notes: List[str], frame: Optional[bool]) -> Any:
    columns["kind"] = np.array(columns["kind"], dtype=str)
    if frame is None or frame:
        try:
            import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        except ImportError:
            if frame:
                raise
        else:
            df = pd.DataFrame(columns)
            df.attrs["notes"] = list(notes)
            return df
    columns["notes"] = list(notes)
    return columns
