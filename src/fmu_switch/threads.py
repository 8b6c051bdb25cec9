"""One BLAS thread for small-matrix work.

All of the package's linear algebra is on 2x2 and 4x4 matrices (stacked
``expm`` in the return map, python-control's ``step_info`` per mode, the
wrist's 4x4 eigenvalues). numpy and scipy each bring an OpenBLAS that starts
one thread per core; on matrices this small a second thread only adds
hand-offs, and under load its spinning workers made the stacked ``expm``
3 to 27 times slower (measured here; see README, "Speed"). :func:`small_matrix_work`
limits BLAS to one thread for the duration of a call or a block and restores
the caller's setting afterwards (threadpoolctl), so a user's own large-matrix
work in the same process keeps its threads.
"""

from __future__ import annotations

import contextlib

__all__ = ["small_matrix_work"]


class small_matrix_work(contextlib.ContextDecorator):
    """Context manager and decorator: BLAS runs one thread inside.

    Without threadpoolctl installed it does nothing (the numbers are the same,
    only slower under load).

    Examples
    --------
    >>> from fmu_switch.threads import small_matrix_work
    >>> with small_matrix_work():
    ...     pass
    """

    def _recreate_cm(self):
        return type(self)()             # a fresh limiter per decorated call (reentrant)

    def __enter__(self):
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:         # pragma: no cover - threadpoolctl is a dependency
            self._limits = None
        else:
            self._limits = threadpool_limits(limits=1, user_api="blas")
        return self

    def __exit__(self, *exc):
        if self._limits is not None:
            self._limits.restore_original_limits()
        return False
