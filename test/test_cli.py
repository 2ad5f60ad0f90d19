"""The tools' command lines: every option explained with its unit or default, ``--version``,
and every bad argument refused with one line naming it and exit code 2 before anything starts
(issue #21 item 4, issue #20).

Each tool runs as its installed entry point (a subprocess) for ``--help``, ``--version`` and
some bad arguments (:data:`BAD_CONSOLE`); the rest of the bad arguments and the README's
options are checked on the same ``main(argv)`` in this process (:func:`run_main`), which
answers alike and costs no interpreter start."""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import random
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
TOOLS = ('usv_demo', 'usv_bench', 'usv_replay', 'usv_bag_recover', 'usv_live')
BAG = ROOT / 'test' / 'data' / 'headon'
#: each console script's function (setup.py's entry_points)
MAINS = {'usv_demo': 'usv_tools.demo', 'usv_bench': 'usv_tools.bench',
         'usv_replay': 'usv_tools.replay', 'usv_bag_recover': 'usv_tools.bag_recover',
         'usv_live': 'usv_tools.live'}


def run(tool: str, *args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    exe = BIN / tool
    assert exe.exists(), f'{exe}: the console script is not installed (scripts/setup.sh)'
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120,
                          cwd=cwd)


def run_main(tool: str, *args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """What :func:`run` returns, from the console script's ``main(argv)`` called in this
    process (in ``cwd``, stdout and stderr captured; the help at the width a subprocess's
    piped output gets: ``COLUMNS`` if set, else 80)."""
    main = importlib.import_module(MAINS[tool]).main
    out, err = io.StringIO(), io.StringIO()
    columns = os.environ.get('COLUMNS')
    os.environ['COLUMNS'] = columns or '80'
    try:
        with contextlib.chdir(cwd), contextlib.redirect_stdout(out), \
                contextlib.redirect_stderr(err):
            try:
                rc = main(list(args))
            except SystemExit as exc:  # as the console script's sys.exit(main()) would
                rc = exc.code
    finally:
        if columns is None:
            del os.environ['COLUMNS']
        else:
            os.environ['COLUMNS'] = columns
    rc = 0 if rc is None else rc if isinstance(rc, int) else 1
    return subprocess.CompletedProcess([tool, *args], rc, out.getvalue(), err.getvalue())


def option_blocks(help_text: str) -> dict[str, str]:
    """``--name`` -> its help text, from argparse's --help output."""
    blocks: dict[str, str] = {}
    current = None
    for line in help_text.splitlines():
        m = re.match(r'^  (-\w, )?(--[\w-]+|\w+)\b(.*)$', line)
        if m:
            current = m.group(2)
            blocks[current] = m.group(3)
        elif current is not None and line.startswith('    '):
            blocks[current] += ' ' + line.strip()
        else:
            current = None
    return blocks


@pytest.mark.parametrize('tool', TOOLS)
def test_every_option_has_help_with_its_default(tool):
    proc = run(tool, '--help')
    assert proc.returncode == 0, proc.stderr
    in_process = run_main(tool, '--help')  # what the other tests read answers alike
    assert (in_process.returncode, in_process.stdout, in_process.stderr) == \
        (proc.returncode, proc.stdout, proc.stderr)
    blocks = option_blocks(proc.stdout)
    assert '--version' in blocks
    for name, text in blocks.items():
        if name in ('--help', '--version', 'bag', 'BAG'):
            continue
        assert 'default' in text, f'{tool} {name}: no default in its help: {text!r}'
    assert 'Exit code' in proc.stdout


@pytest.mark.parametrize('tool', TOOLS)
def test_version(tool):
    proc = run(tool, '--version')
    assert proc.returncode == 0 and re.fullmatch(rf'{tool} \d+\.\d+\.\d+ \(usv_planner\)\n',
                                                 proc.stdout), proc.stdout + proc.stderr


def _file(tmp_path: Path) -> Path:
    f = tmp_path / 'a_file'
    f.write_text('x')
    return f


# (tool, arguments, the argument the one line must name); {file} is a plain file
BAD = [
    ('usv_demo', ['--out', '{file}'], '--out'),
    ('usv_demo', ['--out', '{file}/under'], '--out'),
    ('usv_demo', ['--time-limit', 'nan'], '--time-limit'),
    ('usv_demo', ['--time-limit', '-5'], '--time-limit'),
    ('usv_demo', ['--real-time-factor', '-inf'], '--real-time-factor'),
    ('usv_demo', ['--real-time-factor', 'nan'], '--real-time-factor'),
    ('usv_demo', ['--iterations', '1e8'], '--iterations'),
    ('usv_demo', ['--iterations', '100000000'], '--iterations'),
    ('usv_demo', ['--iterations', '0'], '--iterations'),
    ('usv_demo', ['--replan-period', '0'], '--replan-period'),
    ('usv_demo', ['--replan-period', 'inf'], '--replan-period'),
    ('usv_demo', ['--seed', '-1'], '--seed'),
    ('usv_demo', ['--wall-timeout', '0'], '--wall-timeout'),
    ('usv_demo', ['--foxglove', '70000'], '--foxglove'),
    ('usv_demo', ['--algorithm', 'dijkstra'], '--algorithm'),
    ('usv_demo', ['--scenario', '{file}'], '--scenario'),
    ('usv_demo', ['--scenario', '/no/such/scenario.yaml'], '--scenario'),
    ('usv_demo', ['--bogus'], '--bogus'),
    ('usv_bench', ['--iterations', '1e8'], '--iterations'),
    ('usv_bench', ['--seeds', '3-1'], '--seeds'),
    ('usv_bench', ['--workers', '0'], '--workers'),
    ('usv_bench', ['--out', '{file}'], '--out'),
    ('usv_bench', ['--algorithms', 'aco,nope'], '--algorithms'),
    ('usv_replay', [str(BAG), '--rate', 'nan'], '--rate'),
    ('usv_replay', [str(BAG), '--rate', '-1'], '--rate'),
    ('usv_replay', [str(BAG), '--tolerance', 'inf'], '--tolerance'),
    ('usv_replay', [str(BAG), '--json', '{file}/under.json'], '--json'),
    ('usv_replay', ['/no/such/bag'], 'bag'),
    ('usv_bag_recover', ['/no/such/bag'], 'BAG'),
    ('usv_bag_recover', ['{file}'], 'BAG'),
    ('usv_live', ['--port', '-1'], '--port'),
    ('usv_live', ['--port', 'http'], '--port'),
]


#: the bad arguments also run through the console scripts: at least one refused while parsing
#: and, where a tool checks after parsing, one refused after it, per tool
BAD_CONSOLE = [
    ('usv_demo', ['--iterations', '0'], '--iterations'),
    ('usv_demo', ['--scenario', '/no/such/scenario.yaml'], '--scenario'),
    ('usv_bench', ['--workers', '0'], '--workers'),
    ('usv_bench', ['--algorithms', 'aco,nope'], '--algorithms'),
    ('usv_replay', ['/no/such/bag'], 'bag'),
    ('usv_bag_recover', ['{file}'], 'BAG'),
    ('usv_live', ['--port', 'http'], '--port'),
]
assert all(case in BAD for case in BAD_CONSOLE)
assert {tool for tool, _, _ in BAD_CONSOLE} == set(TOOLS)


def _bad_ids(v):
    return v if isinstance(v, str) else ' '.join(v) if isinstance(v, list) else None


@pytest.mark.parametrize('tool,args,names', BAD, ids=_bad_ids)
def test_bad_argument_one_line_exit_2(tool, args, names, tmp_path):
    _check_bad_argument(run_main, tool, args, names, tmp_path)


@pytest.mark.parametrize('tool,args,names', BAD_CONSOLE, ids=_bad_ids)
def test_bad_argument_one_line_exit_2_console_script(tool, args, names, tmp_path):
    proc = _check_bad_argument(run, tool, args, names, tmp_path)
    in_process = _check_bad_argument(run_main, tool, args, names, tmp_path)
    assert (in_process.returncode, in_process.stdout, in_process.stderr) == \
        (proc.returncode, proc.stdout, proc.stderr)


def _check_bad_argument(runner, tool, args, names, tmp_path) -> subprocess.CompletedProcess:
    file = _file(tmp_path)
    args = [a.replace('{file}', str(file)) for a in args]
    out = tmp_path / 'out'
    if tool in ('usv_demo', 'usv_bench') and '--out' not in args:
        args += ['--out', str(out)]
    proc = runner(tool, *args, cwd=tmp_path if tool != 'usv_demo' else ROOT)
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and 'Traceback' not in proc.stderr, proc.stderr
    assert lines[0].startswith(f'{tool}: error: ') and names in lines[0], lines[0]
    assert proc.stdout == ''
    assert not out.exists(), 'a bad argument must stop before anything is created'
    return proc


def test_real_time_factor_inf_is_as_fast_as_possible():
    """README: 0 or inf = as fast as the loop goes (the simulator node's 0)."""
    from usv_tools.demo import parse_args

    assert parse_args(['--real-time-factor', 'inf']).real_time_factor == 0.0
    assert parse_args(['--real-time-factor', '0']).real_time_factor == 0.0
    assert parse_args(['--real-time-factor', '100']).real_time_factor == 100.0
    assert parse_args([]).foxglove is None
    assert parse_args(['--foxglove']).foxglove == 8765
    assert parse_args(['--foxglove', '0']).foxglove == 0


def test_bag_recover_flipped_bytes_one_line_exit_2(tmp_path):
    bag = tmp_path / 'headon'
    shutil.copytree(BAG, bag)
    mcap = next(bag.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    rng = random.Random(1)
    for _ in range(200):
        data[rng.randrange(len(data))] ^= 0xFF
    mcap.write_bytes(bytes(data))
    proc = run('usv_bag_recover', str(bag))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and 'Traceback' not in proc.stderr, proc.stderr
    assert str(bag) in lines[0] and 'damaged at byte' in lines[0]
    assert (bag / (mcap.name + '.damaged')).read_bytes() == bytes(data)  # original kept


def test_readme_names_only_options_that_exist():
    """Every ``--option`` the README names for a tool is in that tool's --help (the README's
    commands are checked against the parsers, so neither drifts). An option belongs to the
    tool named last before it in the same paragraph, bullet or code line."""
    helps = {tool: run_main(tool, '--help').stdout for tool in TOOLS}
    readme = (ROOT / 'README.md').read_text()
    blocks = re.split(r'\n\s*\n|\n(?=- )|\n(?=```)', readme)
    token = re.compile(r'(?<![\w-])(' + '|'.join(TOOLS) + r')(?![\w-])|(?<![\w-])(--[a-z][a-z-]*)'
                       r'|([\w/.-]+\.(?:py|sh))')  # a script named: its options are its own
    checked = 0
    for block in blocks:
        for line in (block.splitlines() if block.lstrip().startswith('```') else [block]):
            tool = None
            for m in token.finditer(line):
                if m.group(1) or m.group(3):
                    tool = m.group(1)
                    continue
                opt = m.group(2)
                if tool is None or opt in ('--ros-args', '--params-file', '--fast'):
                    continue
                checked += 1
                assert re.search(rf'(?<![\w-]){re.escape(opt)}(?![\w-])', helps[tool]), \
                    f'README names {tool} {opt}, which its --help does not list: {line!r}'
    assert checked >= 25, checked


def test_live_on_a_taken_port_one_line_exit_2():
    import socket

    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen(1)
        taken = s.getsockname()[1]
        proc = run('usv_live', '--port', str(taken))
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and 'Traceback' not in proc.stderr and '--port' in lines[0], \
        proc.stderr


def test_demo_summary_of_a_run_stopped_before_its_first_state():
    """A demo stopped by a signal before the simulator's first state has a summary whose
    closest approaches are null (JSON has no inf/nan): the printout shows '—' instead of
    failing (it failed once, exit 1 instead of 130, in a fresh-clone run)."""
    import json

    from usv_tools.demo import format_summary
    summary = json.loads(json.dumps({
        'reached_goal': False, 'travel_time_s': 0.0, 'safe': False, 'collisions': 0,
        'cpa': {'1': {'centre_m': None, 'centre_t_s': None, 'hull_m': None, 'hull_t_s': None}},
        'colregs': [{'vessel': 1, 'kind': 'head_on', 'risk': False, 'cpa_m': None}],
        'replans': 0}))
    text = format_summary(summary)
    assert 'closest approach V1' in text and '— m hull to hull' in text
    assert 'no risk of collision (CPA — m)' in text
