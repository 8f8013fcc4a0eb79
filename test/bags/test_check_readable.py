"""check-bag's lines as a person reads them (issue 22, item 9), on the in-process session.

The session (:mod:`support.session_bag`) is a node's recording on one clock that ends with
the node's shutdown (its zero ~/velocity_command); changed here: its log times moved to a
wall clock far from the stamps (a node on sim time), its shutdown zero taken out (a
recording stopped while the node ran on), its ~/joint_states left out.
"""

from lift_kinematics import cli
from lift_kinematics.bags.check import check_bag
from support.bags import _options
from support.mutations import drop, Mutation, of_kind, SESSION

SIM_OFFSET_NS = 1_798_000_000 * 10**9  # a wall clock in 2026 against sim stamps near 0


def _text(change, tmp_path, name='bag'):
    """Return check-bag's report text of the session changed by ``change`` (it passes)."""
    report = check_bag(Mutation(name, 'readable', SESSION, change, 'pass').write(
        tmp_path / name), _options())
    assert not report.problems, report.text()
    return report.text()


def _lines(text, part):
    """Return the report's lines that hold ``part``."""
    return [line for line in text.splitlines() if part in line]


def test_receive_latency_only_where_stamps_and_log_times_are_one_clock(tmp_path):
    one = _text(lambda records: records, tmp_path, 'one')
    assert _lines(one, 'receive latency') == [
        '  receive latency (log time - header stamp): median 0.200 ms, max 45.230 ms']
    other = _text(lambda records: [r.at(r.log_ns + SIM_OFFSET_NS) for r in records], tmp_path,
                  'other')
    assert _lines(other, 'receive latency') == [
        '  receive latency not reported: the log times are 1798000000.000 s (median) after '
        'the header stamps, not one clock (the node on sim time, the recorder on the wall '
        'clock)']


def test_the_zero_at_shutdown_only_after_a_shutdown(tmp_path):
    whole = _text(lambda records: records, tmp_path, 'whole')
    (line,) = [line for line in _lines(whole, 'velocity_command: ') if 'values' in line]
    assert line.endswith(', 1 the zero at shutdown'), line

    running = _text(lambda records: drop(records, of_kind(records, 'velocity_command')[-1:]),
                    tmp_path, 'running')
    (line,) = [line for line in _lines(running, 'velocity_command: ') if 'values' in line]
    assert 'shutdown' not in line and line.endswith('a delivery burst or a loss nearby)'), line


def test_the_not_checked_line_names_only_its_own_topics(tmp_path):
    text = _text(lambda records: [r for r in records if not r.topic.endswith('/joint_states')],
                 tmp_path)
    assert _lines(text, 'not in the bag, not checked') == [
        "  not in the bag, not checked: ~/joint_states (an older node's recording, an output "
        'switched off)']


def test_an_empty_directory_holds_no_bag(tmp_path, capsys):
    (tmp_path / 'empty').mkdir()
    assert cli.main(['check-bag', str(tmp_path / 'empty')]) == 1
    assert capsys.readouterr().out == (
        f'FAIL: 1 problem(s):\n  - {tmp_path / "empty"} holds no bag: no metadata.yaml and no '
        'storage file (.db3 or .mcap)\n')
