"""``python -m benchmarks --help`` lists every benchmark with what it measures, without running any."""

from benchmarks.__main__ import main, names


def test_help_names_every_benchmark_and_what_it_measures(capsys):
    """Red if main() stops answering --help (it would refuse it as 'no such benchmark', exit 2) or a summary is empty."""
    assert main(["--help"]) == 0
    lines = capsys.readouterr().out.splitlines()
    for name in names():
        described = [line for line in lines if line.split()[:1] == [name]]
        assert described and len(described[0].split()) > 3, (name, lines)
