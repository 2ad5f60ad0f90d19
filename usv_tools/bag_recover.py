"""``usv_bag_recover``: make a bag whose recorder was killed readable again.

    usv_bag_recover BAG

Rebuilds ``BAG/<name>.mcap`` (keeping the original as ``<name>.mcap.damaged``) and
``BAG/metadata.yaml`` from what is on disk, with
:func:`usv_interfaces_py.recovery.recover_bag`; a complete bag is left untouched.
Prints one line per topic (``TOPIC COUNT``) on stdout and a one-line status on
stderr. Exit code 0: the bag is readable; 2: ``BAG`` is not a bag, or its file is
damaged in the middle (flipped or overwritten bytes: a record that fails its CRC or
does not decode, which a killed recorder does not leave) — one line on stderr; the
messages before the damage are kept, the original as ``<name>.mcap.damaged``.
"""

from __future__ import annotations

import sys

from usv_interfaces_py.errors import BagError

from .cli import Parser, existing_dir


def main(argv: list[str] | None = None) -> int:
    parser = Parser(prog='usv_bag_recover', description=__doc__.split('\n')[0],
                    epilog='Exit code 0: the bag is readable; 2: BAG is not a bag, or is damaged\n'
                    'in the middle (flipped bytes; one line naming it).')
    parser.add_argument('bag', metavar='BAG', type=existing_dir,
                        help='bag directory (holding <name>.mcap and metadata.yaml)')
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a bad argument (2, one line)
        return int(exc.code or 0)
    # after the arguments: --help, --version and a bad argument answer without loading the
    # MCAP and rosbags readers
    from usv_interfaces_py.recovery import recover_bag

    try:
        report = recover_bag(args.bag)
    except BagError as exc:
        print(f'usv_bag_recover: {exc}', file=sys.stderr)
        return 2
    except Exception as exc:
        print(f'usv_bag_recover: {args.bag}: cannot be recovered ({type(exc).__name__}: '
              f'{" ".join(str(exc).split())})', file=sys.stderr)
        return 2
    if report.stopped.startswith('corrupt'):  # damage mid-file, not a cut-off recording
        print(f'usv_bag_recover: {args.bag}: damaged at byte {report.bytes_read} of '
              f'{report.bytes_total} ({report.stopped.removeprefix("corrupt: ")}), not cut '
              f'off by a kill: kept the {report.message_count} messages before the damage, '
              f'original kept as {report.damaged}', file=sys.stderr)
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
