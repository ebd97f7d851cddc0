"""The ``kiricalc`` command: design queries as tables or JSON. No physics here.

One module a group of commands: :mod:`.closed_form` (predict, stiffness, sweep),
:mod:`.inverse` (rescale, design), :mod:`.batch`, :mod:`.reference` (derive, materials, paper),
:mod:`.fe` (verify, threshold), :mod:`.bistability` (landscape) and :mod:`.campaign`
(campaign, calibrate). The options they
share and the design they describe are in :mod:`.options`; the exit statuses and the turning
of errors into stderr lines in :mod:`._app`; scene files in :mod:`.scene`; an FE check's
progress in :mod:`.progress`; the FE checks of ``--verify`` in :mod:`.verified`.

Exit status: 0 success; 2 bad option value or usage; 3 the design asked for is infeasible (an
answer, explained in the output); 4 ``batch`` finished but some rows were bad; 5 an FE solve
failed (``verify``; ``campaign``: some point failed); 6 answered, but outside the model's
validity (a pre-stretch beyond the substrate's fitted stretch range).
"""

# each module registers its commands; the import order is the order of `kiricalc --help`
from . import closed_form  # noqa: F401, I001
from . import inverse  # noqa: F401
from . import batch  # noqa: F401
from . import reference  # noqa: F401
from . import fe  # noqa: F401
from . import bistability  # noqa: F401
from . import campaign  # noqa: F401
from ._app import (
    EXIT_BAD_INPUT,
    EXIT_BAD_ROWS,
    EXIT_FE_FAILED,
    EXIT_INFEASIBLE,
    EXIT_OUTSIDE_VALIDITY,
    Fail,
    app,
    main,
)

__all__ = [
    "app",
    "main",
    "Fail",
    "EXIT_BAD_INPUT",
    "EXIT_INFEASIBLE",
    "EXIT_BAD_ROWS",
    "EXIT_FE_FAILED",
    "EXIT_OUTSIDE_VALIDITY",
]
