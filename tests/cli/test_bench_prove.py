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
    assert report["complete"] is True


def test_bench_prove_report_grows_problem_by_problem(tmp_path, monkeypatch):
    import bracketalg.cli.bench_prove as bench

    f = tmp_path / "p.txt"
    f.write_text(
        "one\na b c = triangle a b c; m = midpoint m b c; n = midpoint n a c ? para m n a b\n"
        "two\na b c = triangle a b c; m = midpoint m a b ? coll a m b\n"
    )
    written = []
    real = bench.atomic_write_json

    def spy(path, data):
        entry = data["files"][str(f)]
        written.append((len(entry["problems"]), entry["complete"]))
        real(path, data)

    monkeypatch.setattr(bench, "atomic_write_json", spy)
    out = tmp_path / "report.json"
    assert main(["bench-prove", str(f), "--timeout", "0", "--quiet", "-o", str(out)]) == 0
    assert written == [(1, False), (2, False), (2, True)]
