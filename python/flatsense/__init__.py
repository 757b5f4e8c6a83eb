"""flatsense: active sensing for differentially flat robots.

Plans the motion of a differentially flat robot (unicycle, planar quadrotor, kinematic car) so
that its estimator learns its state as well as possible: the path of the flat outputs is a
B-spline whose control points maximise the mu-norm of the Constructibility Gramian, computed
exactly (method ``as``) or through the Brunovsky form of the flat system (``as-fl`` and its two
variants).

>>> import flatsense
>>> scenario = flatsense.Scenario.load("unicycle")
>>> plan = scenario.plan("as-fl", seed=1)
>>> plan.status
'converged'
>>> plan.control_points.shape
(6, 2)

The classes are those of the Rust library, through the extension module
``flatsense._flatsense``; ``Scenario.plan`` and ``Scenario.evaluate`` give the numbers of
``flatsense plan --json`` and ``flatsense evaluate --json`` bit for bit (docs/python.md).
"""

from ._flatsense import BUILTIN_NAMES, METHODS, Plan, Results, Scenario, __version__, merge

__all__ = ["BUILTIN_NAMES", "METHODS", "Plan", "Results", "Scenario", "__version__", "merge"]
