"""``python -m quadproj.cli``: the quadproj command."""
import sys

from .main import main

sys.exit(main())
