"""One spelling of "canceled" in code, messages and docs: the US one, as ROS actions' CANCELED."""

import re
import subprocess

from support.constants import REPO

BRITISH = re.compile(r'cancell(ed|ing)', re.IGNORECASE)


def test_canceled_is_spelt_one_way():
    files = subprocess.run(['git', 'ls-files'], cwd=REPO, capture_output=True, text=True,
                           check=True).stdout.split()
    found = []
    for name in files:
        try:
            text = (REPO / name).read_text(encoding='utf-8')
        except (UnicodeDecodeError, IsADirectoryError, FileNotFoundError):
            continue  # binary (bags, images)
        found += [f'{name}:{n}' for n, line in enumerate(text.splitlines(), 1)
                  if BRITISH.search(line)]
    assert not found, found
