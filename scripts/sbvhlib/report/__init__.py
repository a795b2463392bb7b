"""REPORT.md from the stored sweep results alone: for each claim of the paper (split
into its parts where they need different data) a verdict that says what the data can show:

  holds            every comparison that decides it lies on the claimed side
  does not hold    some comparison lies on the other side, or inside the equivalence margin
  inconclusive     neither, at the precision reached (the report says what would decide it)
  cannot be tested on this machine   it needs more threads (or a device) than the data have

How (see "Method" in the report): every sample is one process; two cells are compared by the
Hodges-Lehmann ratio of their samples with its distribution-free 95% interval; a comparison is
decided by one-sided Mann-Whitney tests against the claim's threshold: a claim holds when every
comparison's test supports it at 5% (an intersection-union test: no correction is needed) and
fails when one comparison's test against it is significant after Holm's correction over the
claim's comparisons; equality claims need an equivalence test (TOST) against a stated margin.
No effect smaller than the machine's noise floor (the bias two identical arms of one
binary, interleaved, show, where their interval excludes 1) is called a difference. Null
controls (the base split in halves; renders of trees identical to the base's) must pass, or
the verdicts resting on them are inconclusive.

scripts/report.py is its command."""

from .claims import CLAIMS, Part
from .controls import Context, measure_noise
from .document import Judged, judge, make_report
from .machines import probe_lines
from .predictions import graphs_by_threads, model_section, predicted_verdicts
from .rules import FAILS, HOLDS, INCONCLUSIVE, UNTESTABLE, Case, between, decide, greater_than, verdict_of
from .utilisation import utilisation_section

__all__ = ["CLAIMS", "FAILS", "HOLDS", "INCONCLUSIVE", "UNTESTABLE", "Case", "Context", "Judged", "Part", "between",
           "decide", "graphs_by_threads", "greater_than", "judge", "make_report", "measure_noise", "model_section",
           "predicted_verdicts", "probe_lines", "utilisation_section", "verdict_of"]
