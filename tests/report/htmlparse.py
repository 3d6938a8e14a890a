"""Read report.html back with the standard library's html.parser (tables, images, ids)."""

from __future__ import annotations

from html.parser import HTMLParser


class ReportParser(HTMLParser):
    """Collects every ``<table id=...>`` as rows of (text, data-value) cells, every
    ``<img src>``, every element id, and the ``<li>`` texts of each ``<ul id>``/``<div>``."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tables: dict[str, list[list[tuple[str, str | None]]]] = {}
        self.headers: dict[str, list[str]] = {}
        self.images: list[str] = []
        self.links: list[str] = []
        self.ids: dict[str, str] = {}
        self.lists: dict[str, list[str]] = {}
        self._table: str | None = None
        self._cell: list[str] | None = None
        self._value: str | None = None
        self._is_th = False
        self._li: list[str] | None = None
        self._list_stack: list[str] = []
        self.title = ""
        self._in_title = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids[a["id"]] = tag
        if tag == "title":
            self._in_title = True
        if tag == "table":
            self._table = a.get("id", f"anon{len(self.tables)}")
            self.tables[self._table] = []
            self.headers[self._table] = []
        elif tag == "tr" and self._table is not None:
            self.tables[self._table].append([])
        elif tag in ("td", "th") and self._table is not None:
            self._cell, self._value, self._is_th = [], a.get("data-value"), tag == "th"
        elif tag == "img":
            self.images.append(a.get("src", ""))
        elif tag == "a":
            self.links.append(a.get("href", ""))
        elif tag in ("ul", "div"):
            self._list_stack.append(a.get("id", ""))
        elif tag == "li":
            self._li = []

    def handle_endtag(self, tag):
        if tag == "title":
            self._in_title = False
        if tag in ("td", "th") and self._cell is not None:
            text = "".join(self._cell).strip()
            if self._is_th:
                self.headers[self._table].append(text)
            else:
                self.tables[self._table][-1].append((text, self._value))
            self._cell = None
        elif tag == "table":
            self.tables[self._table] = [r for r in self.tables[self._table] if r]
            self._table = None
        elif tag == "li" and self._li is not None:
            key = next((k for k in reversed(self._list_stack) if k), "")
            self.lists.setdefault(key, []).append("".join(self._li).strip())
            self._li = None
        elif tag in ("ul", "div") and self._list_stack:
            self._list_stack.pop()

    def handle_data(self, data):
        if self._in_title:
            self.title += data
        if self._cell is not None:
            self._cell.append(data)
        if self._li is not None:
            self._li.append(data)


def parse_report(path) -> ReportParser:
    p = ReportParser()
    p.feed(open(path, encoding="utf-8").read())
    p.close()
    return p
