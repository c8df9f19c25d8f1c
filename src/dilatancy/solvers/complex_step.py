"""The complex-step derivative, shared by every solver that linearises by it.

``f'(x) = Im f(x + i h) / h + O(h^2)`` with no subtractive cancellation, so ``h`` can be
far below any quantity's scale: the derivative is exact to roundoff for residuals that are
analytic in their arguments (the model's are: closures, products, square roots of sums of
squares, never ``abs`` of a perturbed quantity).
"""

from __future__ import annotations

__all__ = ["COMPLEX_STEP"]

#: The step ``h``: ``h^2`` (the truncation error, relative) is far below double precision
#: at any scale of the model's quantities, and ``h`` times them stays a normal number.
#: (The collocation's value since it existed: the committed fits of the rate models, whose
#: linearisation is the complex step, are reproduced with it.)
COMPLEX_STEP = 1e-100
