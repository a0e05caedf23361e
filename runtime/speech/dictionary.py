"""The pronouncing dictionary the recogniser hears words with: pocketsphinx's bundled CMU dictionary.

A recogniser can only hear a word it can pronounce. ``coldc build`` looks every grammar word up here
and gives the words the dictionary lacks phones of their own (from the grammar's spoken forms); a
cell's names are given phones the same way when a session starts (:mod:`coldrt.speech.cell_names`).
The phones are ARPAbet, the phone set of the bundled US-English acoustic model.
"""

from __future__ import annotations

import re
from functools import cache, cached_property
from pathlib import Path

_ALTERNATIVE = re.compile(r"\(\d+\)$")  # "the(2)": the dictionary's second pronunciation of "the"


class PronouncingDictionary:
    """Words and their phones (the first pronunciation a word is listed with)."""

    def __init__(self, entries: dict[str, str], source: str):
        self._entries = entries
        self.source = source  # where the entries were read from, for messages

    @cached_property
    def phone_set(self) -> frozenset[str]:
        """The phones the words are spelled with: the acoustic model's phone set."""
        return frozenset(phone for phones in self._entries.values() for phone in phones.split())

    @classmethod
    def bundled(cls) -> PronouncingDictionary:
        """pocketsphinx's cmudict-en-us.dict (read once per process)."""
        return _bundled()

    @classmethod
    def read(cls, path: str | Path) -> PronouncingDictionary:
        """A dictionary in CMU format: a word, then its phones, one word a line."""
        entries: dict[str, str] = {}
        for line in Path(path).read_text(encoding="utf-8").splitlines():
            word, _, phones = line.partition(" ")
            if word and not (word.endswith(")") and _ALTERNATIVE.search(word)):
                entries.setdefault(word, phones.strip())
        return cls(entries, str(path))

    def phones(self, word: str) -> str | None:
        """``"M IH L"`` for ``"mill"``; None for a word the dictionary lacks."""
        return self._entries.get(word)

    def spoken(self, phrase: str) -> str | None:
        """The phones of a phrase of dictionary words, joined; None if one of them is missing."""
        found = [self._entries.get(word) for word in phrase.split()]
        if not found or None in found:
            return None
        return " ".join(phones for phones in found if phones is not None)

    def unknown_phones(self, phones: str) -> tuple[str, ...]:
        """The phones of ``phones`` the acoustic model has no model of (none: every phone is known)."""
        return tuple(dict.fromkeys(phone for phone in phones.split() if phone not in self.phone_set))

    def __contains__(self, word: object) -> bool:
        return word in self._entries


@cache
def _bundled() -> PronouncingDictionary:
    import pocketsphinx  # the wheel carries the US-English model and its dictionary

    return PronouncingDictionary.read(Path(pocketsphinx.get_model_path()) / "en-us" / "cmudict-en-us.dict")


_ONES = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve",
         "thirteen", "fourteen", "fifteen", "sixteen", "seventeen", "eighteen", "nineteen")
_TENS = ("", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety")
_SPELLED_UP_TO = 3  # letters of a run the dictionary lacks are said one by one up to this long ("cnc")


def number_words(digits: str) -> str:
    """``"12"`` -> ``"twelve"``, ``"40"`` -> ``"forty"``, ``"305"`` -> ``"three hundred five"``; a number
    with a leading zero or of more than three digits digit by digit (``"007"`` -> ``"zero zero seven"``)."""
    if len(digits) > 3 or (len(digits) > 1 and digits.startswith("0")):
        return " ".join(_ONES[int(digit)] for digit in digits)
    number = int(digits)
    words = [_ONES[number // 100], "hundred"] if number >= 100 else []
    rest = number % 100
    if rest >= 20:
        words += [_TENS[rest // 10]] + ([_ONES[rest % 10]] if rest % 10 else [])
    elif rest or not words:
        words.append(_ONES[rest])
    return " ".join(words)


def spoken_name(name: str, dictionary: PronouncingDictionary) -> str | None:
    """How a name made of words and numbers is said: ``"mill4"`` -> ``"mill four"``, ``"cnc12b"`` ->
    ``"c n c twelve b"``, ``"drill_press"`` -> ``"drill press"``; None when a run of letters is neither
    in the dictionary nor short enough to spell."""
    runs = re.findall(r"[a-z]+|[0-9]+|[^a-z0-9]", name.lower())
    said: list[str] = []
    for run in runs:
        if run.isdigit():
            said.append(number_words(run))
        elif run in dictionary:
            said.append(run)
        elif run.isalpha() and len(run) <= _SPELLED_UP_TO and all(letter in dictionary for letter in run):
            said.append(" ".join(run))
        elif run not in "_-.":
            return None
    return " ".join(said) or None
