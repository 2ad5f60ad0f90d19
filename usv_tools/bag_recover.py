"""``usv_bag_recover``: make a bag whose recorder was killed readable again.

    usv_bag_recover BAG

Rebuilds ``BAG/<name>.mcap`` (keeping the original as ``<name>.mcap.damaged``) and
``BAG/metadata.yaml`` from what is on disk, with
:func:`usv_interfaces_py.recovery.recover_bag`; a complete bag is left untouched.
Prints one line per topic (``TOPIC COUNT``) on stdout and a one-line status on
stderr. Exit code 0: the bag is readable; 2: ``BAG`` is not a bag (one line on
stderr).
"""

from __future__ import annotations

import argparse
import sys

from usv_interfaces_py.errors import BagError
from usv_interfaces_py.recovery import recover_bag


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='usv_bag_recover', description=__doc__.split('\n')[0])
    parser.add_argument('bag', help='bag directory (holding <name>.mcap and metadata.yaml)')
    args = parser.parse_args(argv)
    try:
        report = recover_bag(args.bag)
    except BagError as exc:
        print(f'usv_bag_recover: {exc}', file=sys.stderr)
        return 2
    for topic, count in sorted(report.counts.items()):
        print(f'{topic} {count}')
    if report.recovered:
        print(f'usv_bag_recover: recovered {report.message_count} messages '
              f'({report.bytes_read} of {report.bytes_total} bytes, {report.stopped}); '
              f'original kept as {report.damaged}', file=sys.stderr)
    else:
        print(f'usv_bag_recover: {report.path} is complete, left untouched', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
