"""``python -m imitlab.course``: the teacher's edition.

    python -m imitlab.course teacher [--out teacher]      # the nbgrader course: source/ and release/
    python -m imitlab.course grade COURSE [--student ID] [--json]   # autograde submitted/, feedback pages
    python -m imitlab.course app [--out build/app]        # the app notebooks for Voilà

A bad option or folder prints one line and exits with code 2.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import ImitlabError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m imitlab.course", description="the teacher's edition of the course")
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("teacher", help="build the nbgrader course from the notebooks")
    t.add_argument("--out", default="teacher")
    g = sub.add_parser("grade", help="autograde the submitted notebooks and write the feedback pages")
    g.add_argument("course")
    g.add_argument("--student", action="append")
    g.add_argument("--json", action="store_true")
    a = sub.add_parser("app", help="write the app notebooks (the tour, the experiment, the order) for Voilà")
    a.add_argument("--out", default="build/app")
    return p


def _print_grades(res: dict) -> None:
    for student, run in res.items():
        rows = run["notebooks"]
        total = sum(r["score"] or 0 for r in rows.values())
        most = sum(r["max_score"] or 0 for r in rows.values())
        print(f"{student}: {total:g} of {most:g} points ({run['seconds']:.0f} s)")
        for name, r in rows.items():
            got = ("not graded: " + " ".join(r["error"]) if r.get("score") is None
                   else f"{r['score']:g}/{r['max_score']:g}")
            print(f"  {name:24s} {got}  {' '.join(r.get('feedback', []))}")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from . import edition

    try:
        if args.command == "teacher":
            names = edition.build_course(args.out)
            print(f"the course is in {args.out}/: source/ (with solutions) and release/ (for learners) of "
                  f"{len(names)} assignments; docs/teaching.md says how to release, collect and grade")
        elif args.command == "grade":
            res = edition.grade(args.course, args.student)
            print(json.dumps(res, indent=1)) if args.json else _print_grades(res)
        else:
            for p in edition.build_app(args.out):
                print(p)
    except ImitlabError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
