#!/usr/bin/env python3
"""Every relative link of the manual (docs/book/src/*.md) and of README.md points at a file
that exists, and every #anchor at a heading of that page (mdBook's anchor rule: lower case,
spaces to '-', other punctuation dropped). Exits 1 naming each broken link."""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
LINK = re.compile(r"(?<!`)\[[^\]]*\]\(([^)\s]+)\)")


def anchors(md: pathlib.Path) -> set:
    out = set()
    in_code = False
    for line in md.read_text().splitlines():
        if line.startswith("```"):
            in_code = not in_code
        if in_code or not line.startswith("#"):
            continue
        text = line.lstrip("#").strip().lower()
        slug = "".join(c for c in text if c.isalnum() or c in " -_").replace(" ", "-")
        out.add(slug)
    return out


def check(md: pathlib.Path) -> list:
    bad = []
    in_code = False
    for n, line in enumerate(md.read_text().splitlines(), 1):
        if line.startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue
        for target in LINK.findall(line):
            if re.match(r"^[a-z]+://|^mailto:", target):
                continue
            path, _, anchor = target.partition("#")
            dest = (md.parent / path).resolve() if path else md
            if not dest.exists():
                bad.append(f"{md.relative_to(ROOT)}:{n}: {target}: no such file")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                bad.append(f"{md.relative_to(ROOT)}:{n}: {target}: no heading #{anchor} there")
    return bad


def main() -> int:
    pages = sorted((ROOT / "docs/book/src").glob("*.md")) + [ROOT / "README.md"]
    bad = [b for p in pages for b in check(p)]
    summary = (ROOT / "docs/book/src/SUMMARY.md").read_text()
    listed = set(re.findall(r"\]\(([^)]+\.md)\)", summary))
    for p in pages:
        if p.parent.name == "src" and p.name != "SUMMARY.md" and p.name not in listed:
            bad.append(f"{p.relative_to(ROOT)}: a page that SUMMARY.md does not list")
    for b in bad:
        print(b)
    print(f"check_book_links: {len(pages)} pages, {len(bad)} broken links")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
