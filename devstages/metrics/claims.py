"""Claims of a paper, tested: the `claims` product and the rule that decides each one.

A claim row says what the paper claims (in its words), what was measured, the value, an interval,
and whether it holds. Only gated rows count in `total`/`held`; a reported row (a number the
paper's text asks to see, such as an error it attributes to bumping into limits) is shown but
decides nothing.

The rule for "A is better than every rival" is an intersection-union test: it holds when A beats
*each* rival in more than half of the paired samples with a one-sided sign test p < alpha. Each
test at level alpha gives the joint claim level alpha, with no multiple-comparison correction.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from devstages.metrics.stats import PairedComparison, paired_compare


@dataclass(frozen=True)
class ClaimResult:
    id: str                              # metric-safe name: claim_<id> is its 0/1 metric
    claim: str                           # the claim, short
    seed_words: str                      # the paper's own words
    measure: str                         # what was measured and the rule that decides
    value: float
    interval: tuple[float, float]
    holds: bool
    gated: bool = True
    detail: dict = field(default_factory=dict)  # per-comparison numbers (JSON-able)

    def to_json(self) -> dict:
        out = asdict(self)
        out["interval"] = [float(v) for v in self.interval]
        return out


class ClaimsTable:
    """The claims of one study; saved as JSON (and shown as a Markdown table)."""

    kind = "claims"

    def __init__(self, rows: list[ClaimResult] | None = None, *, title: str = "",
                 notes: tuple[str, ...] = ()) -> None:
        self.rows = list(rows or [])
        self.title = title
        self.notes = tuple(notes)

    @property
    def gated(self) -> list[ClaimResult]:
        return [r for r in self.rows if r.gated]

    @property
    def total(self) -> int:
        return len(self.gated)

    @property
    def held(self) -> int:
        return sum(1 for r in self.gated if r.holds)

    def failing(self) -> list[ClaimResult]:
        return [r for r in self.gated if not r.holds]

    def metrics(self) -> dict[str, float]:
        """claims_total, claims_held and claim_<id> = 1/0 per gated row."""
        out = {"claims_total": float(self.total), "claims_held": float(self.held)}
        out.update({f"claim_{r.id}": float(r.holds) for r in self.gated})
        return out

    def to_markdown(self) -> str:
        lines = [f"# {self.title}" if self.title else "# Claims", "",
                 f"{self.held} of {self.total} gated claims hold.", "",
                 "| claim | paper's words | measure | value | interval | holds |",
                 "|---|---|---|---|---|---|"]
        for r in self.rows:
            verdict = ("yes" if r.holds else "**NO**") if r.gated else "reported"
            lines.append(f"| {r.claim} | \"{r.seed_words}\" | {r.measure} | {r.value:.4g} | "
                         f"[{r.interval[0]:.4g}, {r.interval[1]:.4g}] | {verdict} |")
        if self.notes:
            lines += [""] + [f"- {n}" for n in self.notes]
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict:
        return {"kind": self.kind, "title": self.title, "notes": list(self.notes),
                "total": self.total, "held": self.held,
                "rows": [r.to_json() for r in self.rows]}

    def save(self, path: Path) -> Path:
        path = Path(path)
        if path.suffix != ".json":
            path = path.with_suffix(".json")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_json(), indent=1, default=_plain))
        return path

    @classmethod
    def load(cls, path: Path) -> "ClaimsTable":
        data = json.loads(Path(path).read_text())
        rows = [ClaimResult(**{**r, "interval": tuple(r["interval"])}) for r in data["rows"]]
        return cls(rows, title=data.get("title", ""), notes=tuple(data.get("notes", ())))


def _plain(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON-able: {type(value).__name__}")


def beats_every_rival(best: str, values: dict[str, np.ndarray], *, lower_is_better: bool,
                      alpha: float, rng: np.random.Generator,
                      rivals: tuple[str, ...] | None = None
                      ) -> tuple[bool, dict[str, PairedComparison], str]:
    """Does `best` beat each rival on paired samples (win rate > 0.5 and sign-test p < alpha)?

    Returns (holds, comparison per rival, the weakest rival: the one with the largest p)."""
    rivals = tuple(r for r in (rivals or tuple(values)) if r != best)
    comps = {r: paired_compare(values[best], values[r], lower_is_better=lower_is_better, rng=rng)
             for r in rivals}
    holds = bool(comps) and all(c.win_rate > 0.5 and c.p_value < alpha for c in comps.values())
    weakest = max(comps, key=lambda r: (comps[r].p_value, -comps[r].win_rate)) if comps else ""
    return holds, comps, weakest
