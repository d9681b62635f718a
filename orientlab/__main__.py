import sys

from orientlab.grading.cli import main

sys.exit(main())
