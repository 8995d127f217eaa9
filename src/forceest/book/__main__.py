"""``python -m forceest.book build|render``."""

import sys

from forceest.book.builder import main

sys.exit(main())
