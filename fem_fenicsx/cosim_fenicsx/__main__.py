"""`python3 -m cosim_fenicsx`: the fenicsx_partner program."""

import sys

from .main import main

sys.exit(main())
