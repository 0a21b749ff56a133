import json

from bracketalg.cli import main


def test_bench_prove_writes_the_report_and_shows_progress(tmp_path, capsys):
    f = tmp_path / "p.txt"
    # the midline is parallel to the third side (true); the median is not an altitude (false)
    f.write_text(
        "median\na b c = triangle a b c; m = midpoint m b c; n = midpoint n a c "
        "? para m n a b\nwrong\na b c = triangle a b c; m = midpoint m b c "
        "? perp a m b c\n"
    )
    out = tmp_path / "report.json"
    assert main(["bench-prove", str(f), "--timeout", "0", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert "1/2]" in captured.err and "2/2]" in captured.err
    report = json.loads(out.read_text())["files"][str(f)]
    assert [p["status"] for p in report["problems"]] == ["proved", "refuted"]
    assert not list(tmp_path.glob("*.tmp*"))  # the atomic write left no temporary file
