"""The results of a network search: ``DIR/results.sqlite``.

Table ``results``, one row per (network, scenario), written as each task
finishes (so a killed search loses nothing it has stored):

========================  ======================================================
network                   expression, e.g. ``c ∥ (k + (c ∥ (c + b)))``
elements                  element count
scenario, road_class,     scenario name, ISO 8608 class, speed [km/h]
speed_kmh
objective                 seat RMS / passive seat RMS, plus the SWS penalty
seat_rms                  seat RMS acceleration [m/s²] at the optimum
sws                       suspension working space (RMS) [m]
transmissibility          rms(seat) / rms(base)
feasible                  1 when SWS ≤ the passive seat's SWS
status                    ``feasible``, ``infeasible``, ``no-response`` (the optimum
                          provably has no stationary response: a pole on or right of the
                          jω axis that an output sees, e.g. no damper at all), or
                          ``undecided`` (refused, and not decidable exactly: see response)
conserved                 the network's conserved mode at s = 0 with the seat, or
                          NULL: ``spring-loop`` (an indeterminate preload) or
                          ``inerter-cutset`` (a trapped momentum); such networks are
                          evaluated in the relaxed state
                          (:func:`isd.search.task.conserved_mode`)
b0                        the seat's parallel inerter [kg]
subckt                    ``.subckt TNET p n params: …`` … ``.ends`` at the optimum
passive_seat_rms,         the passive seat's metrics on the same road
passive_sws,
passive_transmissibility
reduction                 1 − seat_rms / passive_seat_rms
formula9                  (BA/BAp + SWS/SWSp + T/Tp) / 3 at the optimum
values                    JSON: element values [N·s/m, N/m, kg] and b0 [kg]
metrics                   JSON: every metric of the optimum
pr_certified              1 when :func:`isd.synthesis.positive_real.certify` shows the T(s) of
                          the stored network positive-real, exactly: coefficients
                          computed as rationals from its stored values, which the
                          subcircuit's own T(s) (MNA) matches to 1e-9
                          (:func:`isd.search.regularity.exact_certificate`)
pr_reason                 the violated condition or the mismatch otherwise
netlist_check_rel         largest relative difference of seat_rms and sws between
                          the batched and the one-design evaluation (NULL when the
                          optimum has no stationary response)
netlist_check_tol         its tolerance: 1e-9, or ~64·eps/ζ for an optimum with a mode
                          of damping ratio ζ that makes the variance ill-conditioned
regular                   1 when the optimum's T(s) is regular (Jiang–Smith), 0 if
                          not
family_regular            1 when every sampled function of the network's family is
                          regular (:func:`isd.search.regularity.family_regularity`:
                          evidence), 0 when one is not (a proof)
regular_witness           JSON: the element values of a non-regular sample, or NULL
mcmillan_degree           McMillan degree of T(s)
evaluations, particles,   the optimiser's work and settings
iterations, polish
seed                      the task's PSO seed
seconds                   wall time of the task [s]
warnings                  JSON list of the numerical warnings raised
response                  NULL when the batched evaluator found the optimum's response;
                          else the exact decision (:mod:`isd.search.response`): why it is
                          infinite, or that it is finite and was evaluated by the
                          one-design path (a mode within rounding of the jω axis)
at_bounds                 JSON: the variables at a bound of their range
                          (``{"t_k2": "low"}``, :meth:`isd.design.optimize.Problem.at_bounds`),
                          NULL when the optimum lies inside the box
optimised_in              NULL when this scenario's own optimisation found the design;
                          else the scenario whose optimum it is (its drive spectrum
                          differs from this one's by a constant factor, so the two share
                          their optimum: :func:`isd.search.scenarios.equivalent_groups`);
                          the metrics are this scenario's, evaluated at that design
========================  ======================================================

Non-finite values are NULL.  Table ``failures`` keeps the tasks that raised
(retried by the next run); table ``meta`` the search settings a resumed run
must share.
"""
from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any, Iterable, Mapping

from isd.errors import IsdError

FILE = "results.sqlite"
#: Column → SQL type of ``results`` (in order).
COLUMNS: dict[str, str] = {
    "network": "TEXT NOT NULL", "elements": "INTEGER NOT NULL", "scenario": "TEXT NOT NULL",
    "road_class": "TEXT", "speed_kmh": "REAL", "objective": "REAL", "seat_rms": "REAL",
    "sws": "REAL", "transmissibility": "REAL", "feasible": "INTEGER", "status": "TEXT",
    "conserved": "TEXT", "b0": "REAL",
    "subckt": "TEXT", "passive_seat_rms": "REAL", "passive_sws": "REAL",
    "passive_transmissibility": "REAL", "reduction": "REAL", "formula9": "REAL",
    "values": "TEXT", "metrics": "TEXT", "pr_certified": "INTEGER", "pr_reason": "TEXT",
    "netlist_check_rel": "REAL", "netlist_check_tol": "REAL",
    "regular": "INTEGER", "family_regular": "INTEGER", "regular_witness": "TEXT",
    "mcmillan_degree": "INTEGER", "evaluations": "INTEGER", "particles": "INTEGER",
    "iterations": "INTEGER", "polish": "INTEGER", "seed": "INTEGER", "seconds": "REAL",
    "warnings": "TEXT", "response": "TEXT", "at_bounds": "TEXT", "optimised_in": "TEXT",
}


class StoreError(IsdError, OSError):
    """The results file cannot be created, read or written."""


class Store:
    """``results.sqlite`` of one search directory.

    Parameters
    ----------
    directory : path
        Created if missing.
    fresh : bool
        Delete the stored results first (``--force``).

    Raises
    ------
    StoreError
        The directory or the database cannot be created or opened.
    """

    def __init__(self, directory: str | Path, fresh: bool = False):
        self.directory = Path(directory)
        self.path = self.directory / FILE
        try:
            if self.directory.exists() and not self.directory.is_dir():
                raise StoreError(f"{self.directory} is a file, not a directory")
            self.directory.mkdir(parents=True, exist_ok=True)
            if fresh:
                for suffix in ("", "-journal", "-wal", "-shm"):
                    Path(str(self.path) + suffix).unlink(missing_ok=True)
            self.db = sqlite3.connect(self.path)
            cols = ", ".join(f'"{c}" {t}' for c, t in COLUMNS.items())
            self.db.executescript(
                f"CREATE TABLE IF NOT EXISTS results ({cols}, PRIMARY KEY (network, scenario));"
                "CREATE TABLE IF NOT EXISTS failures (network TEXT NOT NULL, scenario TEXT NOT "
                "NULL, error TEXT, seconds REAL, PRIMARY KEY (network, scenario));"
                "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);")
            have = [r[1] for r in self.db.execute("PRAGMA table_info(results)")]
            missing = [c for c in COLUMNS if c not in have]
            if any("NOT NULL" in COLUMNS[c] for c in missing):
                raise StoreError(f"{self.path}: not a results table of this version (no column "
                                 f"'{missing[0]}'); use --force to start afresh")
            for c in missing:  # columns added since the table was made: NULL in its old rows
                self.db.execute(f'ALTER TABLE results ADD COLUMN "{c}" {COLUMNS[c]}')
            self.db.commit()
        except (OSError, sqlite3.Error) as exc:
            raise StoreError(f"cannot use {self.path}: {getattr(exc, 'strerror', None) or exc}") \
                from None

    # ------------------------------------------------------------------ reading
    def keys(self) -> set[tuple[str, str]]:
        """The stored (network, scenario) pairs that hold a result.

        Rows of status ``spring-loop`` / ``inerter-cutset`` were stored by versions
        that could not evaluate networks with a conserved mode at s = 0; they hold
        no optimum and are run again on resume (and replaced).
        """
        return set(self.db.execute("SELECT network, scenario FROM results WHERE status IS NULL "
                                   "OR status NOT IN ('spring-loop', 'inerter-cutset')"))

    def rows(self, where: str = "", args: Iterable[Any] = ()) -> list[dict[str, Any]]:
        """Stored rows as dictionaries, ordered by scenario, elements, objective."""
        cur = self.db.execute(f"SELECT * FROM results {where} ORDER BY scenario, elements, "
                              "objective IS NULL, objective, network", tuple(args))
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r)) for r in cur]

    def scenarios(self) -> dict[str, tuple[str, float]]:
        """Stored scenario name → (road class, speed [km/h])."""
        return {n: (c, v) for n, c, v in
                self.db.execute("SELECT DISTINCT scenario, road_class, speed_kmh FROM results")}

    def meta(self) -> dict[str, Any]:
        """The stored search settings."""
        return {k: json.loads(v) for k, v in self.db.execute("SELECT key, value FROM meta")}

    def failures(self) -> list[dict[str, Any]]:
        cur = self.db.execute("SELECT network, scenario, error, seconds FROM failures")
        return [dict(zip(("network", "scenario", "error", "seconds"), r)) for r in cur]

    # ------------------------------------------------------------------ writing
    def set_meta(self, meta: Mapping[str, Any]) -> None:
        self._write("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
                    [(k, json.dumps(v)) for k, v in meta.items()])

    def add(self, row: Mapping[str, Any]) -> None:
        """Store one result (replacing a stored one of the same key) and commit."""
        cols = ", ".join(f'"{c}"' for c in COLUMNS)
        marks = ", ".join("?" for _ in COLUMNS)
        self._write(f"INSERT OR REPLACE INTO results ({cols}) VALUES ({marks})",
                    [tuple(row.get(c) for c in COLUMNS)],
                    ("DELETE FROM failures WHERE network = ? AND scenario = ?",
                     (row["network"], row["scenario"])))

    def add_failure(self, network: str, scenario: str, error: str, seconds: float) -> None:
        self._write("INSERT OR REPLACE INTO failures VALUES (?, ?, ?, ?)",
                    [(network, scenario, error, seconds)])

    def _write(self, sql: str, rows: list[tuple], also: tuple | None = None) -> None:
        try:
            with self.db:
                self.db.executemany(sql, rows)
                if also:
                    self.db.execute(*also)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot write {self.path}: {exc}") from None

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def row_network(row: Mapping[str, Any]):
    """A stored row's network at its optimum values, as the project's tree network
    (:func:`isd.search.enumerate.network`; internal nodes ``i1, i2, …``).

    Values come from the ``values`` column by element name (``c1``, or the search
    parameter ``t_c1``); an element without a stored value is 1 [SI].

    Raises
    ------
    ValueError
        The ``network`` column is not an expression, or a value is not positive and finite.
    """
    from isd.search.enumerate import element_names, network, parse_expression

    net = parse_expression(row["network"])
    stored = json.loads(row["values"]) if row.get("values") else {}
    return network(net, {n: float(stored.get(n, stored.get(f"t_{n}", 1.0)))
                         for n in element_names(net)})
