"""The paths the path tests share: the paper arm's home on the Fig. 9 line, and that line."""

import numpy as np

from drake_hyperik.paths._tasks import line_path

MM = 1e-3
# Tip at (45, -25, 25) mm, the start of LINE (the fig09_line scenario's home).
HOME = np.radians([-29.05, -51.11, 0, 23.76, 0, 57.83, 0, 48.22, 0])
LINE = line_path(np.array([45, -25, 25]) * MM, np.array([45, 25, 45]) * MM, 12)
