"""The campaign store loses nothing: checked appends, repair that moves bad lines aside,
rows valid only by the row schema, --report-only writes nothing (no simulation here)."""

import base64
import errno
import json
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadftc_pyomo.errors import UserError
from quadftc_pyomo.studies.campaign import engine
from quadftc_pyomo.studies.campaign import store as store_mod
from quadftc_pyomo.studies.campaign.store import (
    CRC,
    REJECTED,
    ROWS,
    STORED_OUTCOMES,
    Store,
    StoreWriteError,
    encode_row,
    read_rows,
    row_problem,
    scan,
)
from tests.conftest import run_cli, tmpfs

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "campaigns" / "tiny.yaml"


def _row(k: int, **extra) -> dict:
    return {"hash": f"{k:016x}", "index": k, "outcome": "completed", "rms_m": 0.01 * k,
            "loss_of_control": False, **extra}


def _lines(path: Path) -> list[bytes]:
    return path.read_bytes().splitlines()


class _Rows:
    """An executor that gives every case a completed row without simulating."""

    def __init__(self):
        self.seen = []

    def run(self, tasks, on_row, on_start=None, stop=lambda: False):
        for h, _, _ in tasks:
            self.seen.append(h)
            on_row(h, {"outcome": "completed", "loss_of_control": False, "wall_s": 0.0})
        return True


def _cli(*args) -> tuple[int, str, str]:
    res = run_cli("campaign", *args)
    return res.returncode, res.stdout, res.stderr


@pytest.fixture
def tiny_rows(tmp_path, monkeypatch):
    """tiny.yaml's 12 cases, each with a row, in ``tmp_path / 'c'``; returns the folder."""
    monkeypatch.setattr(engine, "_executor", lambda *a: _Rows())
    out = tmp_path / "c"
    code, _, err = _cli(TINY, "--out", out, "--no-report", "--quiet")
    assert code == 0, err
    assert len(_lines(out / ROWS)) == 12
    return out


# ------------------------------------------------------------------ appends are checked
def test_full_disk_stops_the_campaign_with_one_line_and_exit_6(tiny_rows, monkeypatch):
    (tiny_rows / ROWS).write_bytes(b"\n".join(_lines(tiny_rows / ROWS)[:5]) + b"\n")
    real, calls = os.write, []

    def full(fd, data):
        if bytes(data[:8]) == b'{"hash":':  # a row of the store
            calls.append(len(data))
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    monkeypatch.setattr(store_mod.os, "write", full)
    code, _, err = _cli(TINY, "--out", tiny_rows, "--no-report", "--quiet")
    assert code == 6 and len(calls) == 1  # stopped at the first row that could not be written
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "disk full" in lines[0] and "rows.jsonl" in lines[0]
    assert len(_lines(tiny_rows / ROWS)) == 5  # the rows before are kept, nothing half written


def test_a_short_write_is_completed_or_cut_off_never_left_half(tmp_path, monkeypatch):
    s = Store(tmp_path)
    s.append(_row(1))
    real = os.write
    state = {"fail": False, "calls": 0}

    def short(fd, data):  # half of what is asked, as a disk filling up does
        if fd != s._fd:
            return real(fd, data)
        state["calls"] += 1
        if state["fail"] and state["calls"] > 1:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, bytes(data[:max(1, len(data) // 2)]))

    monkeypatch.setattr(store_mod.os, "write", short)
    s.append(_row(2))  # the rest of the line is written by the next writes
    assert state["calls"] > 1
    state.update(fail=True, calls=0)
    with pytest.raises(StoreWriteError) as info:
        s.append(_row(3))
    assert info.value.exit_code == 6 and "disk full" in str(info.value)
    monkeypatch.undo()
    s.close()
    assert (tmp_path / ROWS).read_bytes() == encode_row(_row(1)) + encode_row(_row(2))


def test_the_pool_lets_a_store_error_through(monkeypatch):
    # pool.py used to swallow the OSError of the row write: every case ran, none was kept
    from quadftc_pyomo.studies.campaign.pool import LocalPool, _Worker

    class Conn:
        def poll(self):
            return True

        def recv(self):
            return {"outcome": "completed"}

    class Proc:
        sentinel = object()

    w = _Worker(Proc(), Conn(), task=("h", 0.0, None))

    def on_row(h, row):
        raise StoreWriteError("rows.jsonl: could not write the row: No space left on device")

    with pytest.raises(StoreWriteError):
        LocalPool(1)._collect(w, [w.conn], on_row)


def test_campaign_json_that_cannot_be_written_stops_before_any_case(tmp_path, monkeypatch):
    import quadftc_pyomo.studies.campaign.engine as eng

    ran = _Rows()
    monkeypatch.setattr(eng, "_executor", lambda *a: ran)

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(eng, "atomic_write_json", full)
    code, _, err = _cli(TINY, "--out", tmp_path / "c", "--no-report", "--quiet")
    assert code == 6 and "campaign.json" in err and "disk full" in err and not ran.seen


# ------------------------------------------------------------------ repair keeps every valid row
BAD_LINES = {
    "garbage": b"#!@ not a row at all",
    "cut_off": b'{"hash": "00000000000000aa", "index": 3, "outco',
    "json_list": b"[1, 2, 3]",
    "blank": b"",
    "hash_only": b'{"hash": "0000000000000003"}',
    "hash_list": b'{"hash": ["x"], "index": 1, "outcome": "completed"}',
    "index_text": b'{"hash": "0000000000000004", "index": "x", "outcome": "completed"}',
    "nan": b'{"hash": "0000000000000005", "index": 5, "outcome": "completed", "rms_m": NaN}',
    "not_utf8": b'{"hash": "\xff\xfe"}',
    "duplicate_key": b'{"hash": "0000000000000006", "hash": "0000000000000007"}',
}


@pytest.mark.parametrize("kind", sorted(BAD_LINES))
def test_one_bad_line_in_the_middle_is_moved_aside_and_every_later_row_stays(tmp_path, kind):
    good = [encode_row(_row(k)) for k in range(6)]
    (tmp_path / ROWS).write_bytes(b"".join(good[:2]) + BAD_LINES[kind] + b"\n"
                                  + b"".join(good[2:]))
    s = Store(tmp_path)
    s.close()
    assert s.finished() == {_row(k)["hash"] for k in range(6)}
    assert (tmp_path / ROWS).read_bytes() == b"".join(good)  # every valid row, in order
    (entry,) = [json.loads(x) for x in _lines(tmp_path / REJECTED)]
    assert entry["line"] == 3 and entry["reason"]
    kept = entry.get("text", "").encode() if "text" in entry else base64.b64decode(
        entry["base64"])
    assert kept == BAD_LINES[kind]  # moved aside as it was, never lost
    s = Store(tmp_path)  # opening again changes nothing
    s.close()
    assert not s.rejected and len(_lines(tmp_path / REJECTED)) == 1


def test_a_cut_off_write_followed_by_a_good_row_keeps_the_row(tmp_path):
    a, b = encode_row(_row(1)), encode_row(_row(2))
    (tmp_path / ROWS).write_bytes(a[:30] + b)  # a short write, then the next row on its line
    s = Store(tmp_path)
    s.close()
    assert s.finished() == {_row(2)["hash"]}  # row 1 is redone, row 2 is kept
    assert (tmp_path / ROWS).read_bytes() == b
    (entry,) = [json.loads(x) for x in _lines(tmp_path / REJECTED)]
    assert entry["text"].encode() == a[:30] + b[:-1] and "kept the 1 whole row" in entry["reason"]


def test_a_row_changed_on_disk_is_not_a_finished_case(tmp_path):
    line = encode_row(_row(1, rms_m=0.125))
    (tmp_path / ROWS).write_bytes(line.replace(b"0.125", b"0.126"))
    rows, rejected = scan((tmp_path / ROWS).read_bytes())
    assert not rows and "changed on disk" in rejected[0]["reason"]


def test_row_schema(tmp_path):
    assert row_problem(json.loads(encode_row(_row(1)))) is None
    assert "16 hex" in row_problem({"hash": "x" * 16, "index": 0, "outcome": "completed"})
    assert "index" in row_problem({"hash": "a" * 16, "index": True, "outcome": "completed"})
    assert "outcome" in row_problem({"hash": "a" * 16, "index": 0, "outcome": "interrupted"})
    r = json.loads(encode_row(_row(1)))
    r["rotor"] = 1.5
    r[CRC] = store_mod.row_crc(r)
    assert "'rotor'" in row_problem(r)
    with pytest.raises(ValueError, match="not a row"):
        encode_row({"hash": "a" * 16, "index": 0, "outcome": "completed", "rotor": "two"})
    assert set(STORED_OUTCOMES) == {"completed", "degraded", "diverged", "error"}


def test_report_only_writes_nothing_and_counts_every_valid_row(tiny_rows):
    lines = _lines(tiny_rows / ROWS)
    bad = b"\n".join(lines[:4] + [b"garbage", b"", b"[1]"] + lines[4:]) + b"\n"
    (tiny_rows / ROWS).write_bytes(bad)
    before = {p.name: p.stat().st_mtime_ns for p in tiny_rows.iterdir()}
    code, out, err = _cli(TINY, "--out", tiny_rows, "--report-only", "--no-report")
    assert code == 0, err
    assert "12/12 cases have a row" in out
    assert "3 line(s) that are not rows" in err and "left in place" in err
    assert (tiny_rows / ROWS).read_bytes() == bad
    assert {p.name: p.stat().st_mtime_ns for p in tiny_rows.iterdir()} == before


def test_report_only_on_an_unfinished_store_says_so_and_exits_7(tiny_rows):
    (tiny_rows / ROWS).write_bytes(b"\n".join(_lines(tiny_rows / ROWS)[:2]) + b"\n")
    code, out, err = _cli(TINY, "--out", tiny_rows, "--report-only", "--no-report")
    assert code == 7 and "2/12 cases have a row" in out
    assert "10 of 12 cases have no row" in err


def test_a_run_after_a_repair_redoes_only_the_moved_cases(tiny_rows, monkeypatch):
    lines = _lines(tiny_rows / ROWS)
    cut = json.loads(lines[5])["hash"]
    lines[5] = lines[5][:40]  # one row cut short in the middle
    (tiny_rows / ROWS).write_bytes(b"\n".join(lines) + b"\n")
    again = _Rows()
    monkeypatch.setattr(engine, "_executor", lambda *a: again)
    code, out, err = _cli(TINY, "--out", tiny_rows, "--no-report", "--quiet")
    assert code == 0 and "12/12" in out and "moved to" in err
    assert again.seen == [cut]  # the 11 other rows are kept, not recomputed


@pytest.mark.parametrize("kind", ["dir", "fifo", "huge"])
def test_a_store_that_is_not_a_regular_file_or_too_big_is_one_line(tmp_path, kind, monkeypatch):
    out = tmp_path / "c"
    out.mkdir()
    if kind == "dir":
        (out / ROWS).mkdir()
    elif kind == "fifo":
        os.mkfifo(out / ROWS)
    else:
        (out / ROWS).write_bytes(encode_row(_row(1)) * 3)
        monkeypatch.setattr(store_mod, "MAX_STORE_BYTES", 100)
    for extra in ((), ("--report-only",)):
        code, _, err = _cli(TINY, "--out", out, "--no-report", "--quiet", *extra)
        assert code == 2 and len(err.strip().splitlines()) == 1 and "rows.jsonl" in err
    with pytest.raises(UserError):
        read_rows(out)


class _FillsTheDisk(_Rows):
    """Rows without simulating; after ``after`` rows the filesystem is filled to the last byte."""

    def __init__(self, folder: Path, after: int):
        super().__init__()
        self.folder, self.after = folder, after

    def run(self, tasks, on_row, on_start=None, stop=lambda: False):
        for h, _, _ in tasks:
            if len(self.seen) == self.after:
                fd = os.open(self.folder / "ballast", os.O_WRONLY | os.O_CREAT | os.O_APPEND)
                try:
                    while os.write(fd, b"\0" * 512) > 0:
                        pass
                except OSError:  # ENOSPC: not one byte is left
                    pass
                finally:
                    os.close(fd)
            self.seen.append(h)
            on_row(h, {"outcome": "completed", "loss_of_control": False, "wall_s": 0.0})
        return True


def test_a_real_full_filesystem_keeps_every_row_written(tmp_path, monkeypatch):
    with tmpfs(tmp_path / "small", "size=256k") as small:
        fill = _FillsTheDisk(small, after=5)
        monkeypatch.setattr(engine, "_executor", lambda *a: fill)
        code, _, err = _cli(TINY, "--out", small / "c", "--no-report", "--quiet")
        assert code == 6, err  # an append after the filling found the disk full
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "disk full" in lines[0] and ROWS in lines[0], err
        rows, rejected = scan((small / "c" / ROWS).read_bytes())
        # the rows' last page took some more rows; the one that did not fit is cut off whole
        assert not rejected and 5 <= len(rows) == len(fill.seen) - 1 < 12


# ------------------------------------------------------------------ generated faults
_hex = st.text("0123456789abcdef", min_size=16, max_size=16)
_ROW = st.fixed_dictionaries({
    "hash": _hex, "index": st.integers(0, 10**6), "outcome": st.sampled_from(STORED_OUTCOMES),
    "rms_m": st.none() | st.floats(allow_nan=False, allow_infinity=False),
    "loss_of_control": st.none() | st.booleans(),
    "error": st.none() | st.text(max_size=20),
    "case.alpha": st.floats(0, 1) | st.just("hold"),
})


def _corrupt(data: bytes, draw) -> bytes:
    """One generated fault applied to the bytes of a store."""
    kind = draw(st.sampled_from(["flip", "truncate", "duplicate", "garbage", "interleave",
                                 "delete", "crlf", "nul"]))
    if not data:
        return data
    if kind == "crlf":  # the file went through a Windows editor
        return data.replace(b"\n", b"\r\n")
    if kind == "nul":  # a crash of the file system: a run of NUL bytes
        i = draw(st.integers(0, len(data)))
        return data[:i] + b"\0" * draw(st.integers(1, 16)) + data[i:]
    if kind == "flip":
        b = bytearray(data)
        for _ in range(draw(st.integers(1, 4))):
            b[draw(st.integers(0, len(b) - 1))] = draw(st.integers(0, 255))
        return bytes(b)
    if kind == "truncate":
        return data[:draw(st.integers(0, len(data)))]
    if kind == "delete":
        i = draw(st.integers(0, len(data) - 1))
        return data[:i] + data[i + draw(st.integers(1, 40)):]
    lines = data.splitlines(keepends=True)
    if kind == "duplicate":
        j = draw(st.integers(0, len(lines) - 1))
        return b"".join(lines[:j + 1] + [lines[j]] * draw(st.integers(1, 3)) + lines[j + 1:])
    if kind == "garbage":
        j = draw(st.integers(0, len(lines)))
        junk = draw(st.binary(max_size=40) | st.sampled_from([b"\n", b"[]\n", b"{}\n",
                                                              b'{"hash"\n']))
        return b"".join(lines[:j]) + junk + b"".join(lines[j:])
    # two writers without the lock: chunks of each stream, in a random merge of both orders
    half = len(lines) // 2
    streams = [b"".join(lines[:half]), b"".join(lines[half:])]
    chunks = [[], []]
    for i, s in enumerate(streams):
        pos = 0
        while pos < len(s):
            n = draw(st.integers(1, max(1, len(s))))
            chunks[i].append(s[pos:pos + n])
            pos += n
    out = []
    while chunks[0] or chunks[1]:
        i = draw(st.integers(0, 1)) if chunks[0] and chunks[1] else (0 if chunks[0] else 1)
        out.append(chunks[i].pop(0))
    return b"".join(out)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rows=st.lists(_ROW, min_size=1, max_size=6, unique_by=lambda r: r["hash"]),
       data=st.data())
def test_generated_faults_lose_no_row_and_keep_no_bad_one(rows, data):
    original = [encode_row(r) for r in rows]
    corrupted = b"".join(original)
    for _ in range(data.draw(st.integers(1, 2))):
        corrupted = _corrupt(corrupted, data.draw)
    by_hash = {json.loads(x)["hash"]: json.loads(x) for x in original}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / ROWS).write_bytes(corrupted)
        s = Store(folder)
        s.close()
        lines = corrupted.split(b"\n")
        if lines[-1] == b"":
            lines.pop()
        # every intact original line is a finished case, with exactly its columns
        for line in original:
            if line.rstrip(b"\n") in [x.strip() for x in lines]:
                row = json.loads(line)
                assert row["hash"] in s.finished()
                assert [r for r in s.rows if r["hash"] == row["hash"]][-1] == row
        # no row is kept that was not written as it is (the checksum sees any change)
        for r in s.rows:
            assert row_problem(r) is None
            assert {k: v for k, v in r.items() if k != CRC} == {
                k: v for k, v in by_hash[r["hash"]].items() if k != CRC}
        # nothing is lost: each line is kept as it was or moved aside as it was
        new = [x.strip() for x in (folder / ROWS).read_bytes().split(b"\n") if x]
        rejected = {}
        if (folder / REJECTED).exists():
            for x in _lines(folder / REJECTED):
                e = json.loads(x)
                rejected[e["line"]] = (e["text"].encode() if "text" in e else
                                       base64.b64decode(e["base64"]))
        for n, line in enumerate(lines, start=1):
            assert rejected.get(n) == line if n in rejected else line.strip() in new
        for x in new:  # the repaired file is strict JSON, one row per line
            assert row_problem(json.loads(x)) is None
        again = Store(folder)  # and opening it again changes nothing
        again.close()
        assert not again.rejected and again.rows == s.rows


@pytest.mark.parametrize("kind", ["foreign", "file", "nul", "too_long"])
def test_an_out_that_is_no_campaign_folder_is_refused_untouched(tmp_path, kind):
    out = {"foreign": tmp_path / "mine", "file": tmp_path / "f.txt", "nul": "a\0b",
           "too_long": tmp_path / ("x" * 5000)}[kind]
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("keep me")
    (tmp_path / "f.txt").write_text("keep me too")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    for extra in ((), ("--report-only",)):
        code, _, err = _cli(TINY, "--out", out, "--no-report", "--quiet", *extra)
        assert code == 2 and len(err.strip().splitlines()) == 1 and "--out" in err, err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


# ------------------------------------------------------------------ found by review
def test_a_line_nested_too_deeply_is_moved_aside_not_a_traceback(tiny_rows):
    with open(tiny_rows / ROWS, "ab") as fh:
        fh.write(b"[" * 200_000 + b"\n" + b'{"hash": ' + b"[" * 200_000 + b"\n")
    for extra in (("--report-only",), ()):
        code, _, err = _cli(TINY, "--out", tiny_rows, "--no-report", "--quiet", *extra)
        assert code == 0 and "Traceback" not in err, err
        assert "nested too deeply" in err or not extra
    assert len(_lines(tiny_rows / ROWS)) == 12
    assert [json.loads(x)["line"] for x in _lines(tiny_rows / REJECTED)] == [13, 14]


def test_a_checksummed_row_stripped_of_its_crc_and_changed_is_not_finished(tiny_rows):
    def legacy(line: bytes) -> dict:  # as a row written before the checksum: every column
        r = json.loads(line)
        del r["crc32"]
        for k in (*store_mod._LEGACY, *store_mod._LEGACY_RUN):
            r.setdefault(k, None)
        return r

    lines = _lines(tiny_rows / ROWS)
    changed = legacy(lines[11])
    changed["rms_m"] = 123.0
    data = b"\n".join([*lines[:11], json.dumps(changed).encode()]) + b"\n"
    rows, rejected = scan(data)
    assert len(rows) == 11 and [e["line"] for e in rejected] == [12]
    assert "after rows that have one" in rejected[0]["reason"]
    # a store written before the checksum, and one resumed since, are read whole
    old = [json.dumps(legacy(x)).encode() for x in lines]
    assert len(scan(b"\n".join(old) + b"\n")[0]) == 12
    resumed = b"\n".join([*old[:6], *lines[6:]]) + b"\n"
    assert len(scan(resumed)[0]) == 12 and not scan(resumed)[1]


def test_a_fifo_for_the_rejected_lines_is_refused_not_waited_on(tiny_rows):
    os.mkfifo(tiny_rows / REJECTED)
    with open(tiny_rows / ROWS, "ab") as fh:
        fh.write(b"garbage\n")
    code, _, err = _cli(TINY, "--out", tiny_rows, "--no-report", "--quiet")
    assert code == 2 and REJECTED in err and "not a regular file" in err, err
    assert len(_lines(tiny_rows / ROWS)) == 13  # nothing changed
