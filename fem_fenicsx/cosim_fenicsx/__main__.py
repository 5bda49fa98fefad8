"""`python3 -m cosim_fenicsx`: the fenicsx_partner program."""

import os
import sys

# Before MPI starts (dolfinx's import): Open MPI's PMIx keeps its shared store in a file it sizes
# by ftruncate, which a file-size limit (RLIMIT_FSIZE) refuses, and MPI_Init then aborts before
# the partner runs; the hash store needs no file. A value the user set is kept.
os.environ.setdefault("PMIX_MCA_gds", "hash")

from .main import main  # noqa: E402

sys.exit(main())
