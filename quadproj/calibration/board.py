"""A planar checkerboard target: its inner corners in the board frame (lengths in the caller's unit)."""
from dataclasses import dataclass

import numpy as np

from ..core.array_types import FloatArray
from ..core.errors import as_finite_float, as_positive_int


@dataclass(frozen=True)
class Checkerboard:
    """``columns`` x ``rows`` inner corners, ``square`` apart. Board frame: corner (i, j) at (i * square,
    j * square, 0), i < columns along x, j < rows along y; its index in an observation is j * columns + i."""

    columns: int
    rows: int
    square: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", as_positive_int(self.columns, "columns"))
        object.__setattr__(self, "rows", as_positive_int(self.rows, "rows"))
        square = as_finite_float(self.square, "square")
        if not square > 0:
            raise ValueError(f"square must be a positive length; got {square}")
        object.__setattr__(self, "square", square)
        if self.columns * self.rows < 4:
            raise ValueError(f"a checkerboard needs at least 4 inner corners; got {self.columns} x {self.rows}")

    @property
    def count(self) -> int:
        """The number of inner corners, rows * columns."""
        return self.columns * self.rows

    @property
    def corners(self) -> FloatArray:
        """(rows * columns, 3) float64: the inner corners in the board frame, row j = index // columns."""
        j, i = np.divmod(np.arange(self.count), self.columns)
        return np.column_stack([i * self.square, j * self.square, np.zeros(self.count)])

    @property
    def center(self) -> FloatArray:
        """(3,) the middle of the corner grid, board frame."""
        return np.array([(self.columns - 1) * self.square / 2, (self.rows - 1) * self.square / 2, 0.0])
