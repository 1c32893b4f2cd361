"""Shared test set-up: every test process gets its own ROS domain, log dir and localhost discovery."""
import os
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='law_nav_roslog_'))
os.environ.setdefault('LAW_NAV_DATA', str(REPO.parent / 'shared' / 'sail'))
os.environ['LAW_NAV_DATA'] = str(Path(os.environ['LAW_NAV_DATA']).resolve())
os.environ['AMENT_PREFIX_PATH'] = os.environ.get('AMENT_PREFIX_PATH', sys.prefix)

CORPUS = Path(os.environ['LAW_NAV_DATA'])
needs_corpus = pytest.mark.skipif(not (CORPUS / 'maps').is_dir(),
                                  reason=f'SAIL corpus not found at {CORPUS} (set LAW_NAV_DATA)')
