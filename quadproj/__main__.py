"""``python -m quadproj``: the quadproj command."""
import sys

from .cli.main import main

sys.exit(main())
