"""The studies of a campaign, one module each, all with the same small interface:

    load(data, source, quick, fields) -> dict   its settings from the campaign file's tables (data), checked,
                                                as fields of verify.campaign.Campaign (fields: those read
                                                by the studies before it)
    run(c, runner) -> dict                      its part of the results (JSON-ready), each unit of work
                                                through the campaign's runner (cached, resumable)
    judge(results) -> dict | None               its part of the verdict (the rule: verify/rule.py), for a
                                                study with a KEY
    headline(part) -> str                       its words in the verdict's one line
    section(results, verdict, out) -> Section   its part of the report (verify/page.py), files into out

and SIDE: "solid" (its units run one after another in the solid's thread) or "ancf" (beside it), and
USES: the other studies whose results its judge and section read. A study one of whose units could not
be computed leaves no results (verify/campaign.py); it, and every study that USES it, is then left out
of the verdict and the report, which say so (INCOMPLETE: verify/verdict.py).
STUDIES is the one list: the order in which they are read, judged and written up. The element
formulations are a dimension of the static and dynamics studies (each runs every element);
`elements` compares them and judges the element row.
"""
from . import dynamics, elements, paraview, picture, second_order, split_iteration, static

STUDIES = (static, picture, dynamics, second_order, elements, split_iteration, paraview)


def study_name(study) -> str:
    """A study's name in the verdict and the report: its module's (verify/studies/NAME.py)."""
    return study.__name__.rsplit(".", 1)[-1]
