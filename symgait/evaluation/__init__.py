"""Parallel and distributed evaluation: map a picklable top-level function over picklable items.

Three backends share one interface (``Evaluator``): ``SerialEvaluator`` (in this process),
``ProcessPoolEvaluator`` (the default: long-lived spawn workers, one per core, with per-item crash
and timeout isolation) and ``DaskEvaluator`` (``pip install symgait[dask]``). ``map`` returns, in
submission order, ``fn(item)`` or an ``EvalFailure`` for every item, so a seeded run gives the same
results whatever the backend or the number of workers. ``make_evaluator`` picks one from the
run's settings. This package knows nothing of what is evaluated.
"""

from symgait.evaluation._base import (EvalFailure, Evaluator, EvaluatorError, SerialEvaluator,
                                      default_workers, describe_exception)
from symgait.evaluation._dask import DaskEvaluator, DaskNotInstalledError
from symgait.evaluation._factory import check_scheduler_address, make_evaluator
from symgait.evaluation._pool import ProcessPoolEvaluator

__all__ = ["EvalFailure", "Evaluator", "EvaluatorError", "SerialEvaluator", "ProcessPoolEvaluator",
           "DaskEvaluator", "DaskNotInstalledError", "make_evaluator", "check_scheduler_address",
           "describe_exception", "default_workers"]
