import sys

from landmark_rl.cli import main

sys.exit(main())
