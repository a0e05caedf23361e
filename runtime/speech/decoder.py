"""The pocketsphinx decoder a recogniser listens with: the bundled acoustic model, the grammar's words.

The grammar comes as coldc wrote it: a finite-state automaton in pocketsphinx's FSG text format (the
minimal automaton of the speech grammar, which pocketsphinx loads quickly), or JSGF (which it expands
inline, fine for small hand-written grammars). Every word of it must have a pronunciation: the
bundled dictionary's, or one the grammar gives (``pronunciations``); a word with neither is an error
here rather than a word the recogniser silently can never hear.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

import pocketsphinx

_SEARCH = "cold"  # the decoder's name for the grammar's search


@dataclass(frozen=True)
class FsgText:
    """A grammar automaton read from FSG text: its start and final states and its transitions
    (from, to, probability, word; no word: a null transition)."""

    name: str
    start: int
    final: int
    transitions: tuple[tuple[int, int, float, str] | tuple[int, int, float], ...]

    @property
    def words(self) -> set[str]:
        return {transition[3] for transition in self.transitions if len(transition) == 4}


def read_fsg_text(text: str) -> FsgText:
    """The automaton of pocketsphinx's FSG text format (FSG_BEGIN, NUM_STATES, START_STATE, FINAL_STATE,
    TRANSITION from to probability [word], FSG_END; '#' comments). Raises ValueError naming the line."""
    name, start, final = "", None, None
    transitions: list[tuple[int, int, float, str] | tuple[int, int, float]] = []
    for number, line in enumerate(text.splitlines(), 1):
        fields = line.split("#", 1)[0].split()
        if not fields:
            continue
        keyword, values = fields[0], fields[1:]
        try:
            if keyword == "FSG_BEGIN":
                name = values[0] if values else ""
            elif keyword in ("START_STATE", "S"):
                start = int(values[0])
            elif keyword in ("FINAL_STATE", "F"):
                final = int(values[0])
            elif keyword in ("TRANSITION", "T"):
                source, target, probability = int(values[0]), int(values[1]), float(values[2])
                if len(values) > 3:
                    transitions.append((source, target, probability, values[3]))
                else:
                    transitions.append((source, target, probability))
            elif keyword not in ("NUM_STATES", "N", "FSG_END"):
                raise ValueError(f"unknown keyword {keyword!r}")
        except (IndexError, ValueError) as error:
            raise ValueError(f"line {number} of the FSG grammar ({line.strip()!r}): {error}") from None
    if start is None or final is None:
        raise ValueError("the FSG grammar has no START_STATE or no FINAL_STATE")
    return FsgText(name, start, final, tuple(transitions))


def jsgf_words(jsgf: str) -> set[str]:
    """The words (terminals) of a JSGF grammar's rules."""
    text = re.sub(r"//[^\n]*|/\*.*?\*/", " ", jsgf, flags=re.DOTALL)
    words: set[str] = set()
    for statement in text.split(";"):
        _, equals, body = statement.partition("=")
        if equals:  # not the header, the grammar's name or an import
            words.update(re.sub(r"\{[^}]*\}|/[^/]*/|<[^>]*>|[()\[\]|*+]", " ", body).split())
    return words


def load_decoder(*, jsgf: str = "", fsg: str = "", pronunciations: Iterable[tuple[str, str]] = ()
                 ) -> pocketsphinx.Decoder:
    """A decoder of the bundled US-English acoustic model and dictionary, searching under ``fsg`` (FSG
    text) if given, else under ``jsgf``. Raises ValueError if the grammar does not parse or uses a word
    with no pronunciation."""
    # bestpath off: no lattice at an utterance's end. Its word posteriors would be the confidences, but it
    # costs with the grammar's looseness (9 s for a 6 s utterance under a 30-word loop, against 0.3 s to
    # decode it); the stability rule's estimate is the confidence instead (coldrt.speech.stability)
    decoder = pocketsphinx.Decoder(lm=None, loglevel="FATAL", bestpath=False)  # its complaints become our messages
    for word, phones in pronunciations:
        if decoder.lookup_word(word) is None:
            decoder.add_word(word, phones, False)
    automaton = read_fsg_text(fsg) if fsg else None
    words = automaton.words if automaton is not None else jsgf_words(jsgf)
    missing = sorted(word for word in words if decoder.lookup_word(word) is None)
    if missing:
        raise ValueError(f"the speech grammar uses words with no pronunciation: {', '.join(missing[:10])}"
                         f"{' ...' if len(missing) > 10 else ''} (give them phones, see docs/cold.md)")
    try:
        if automaton is not None:
            model = decoder.create_fsg(automaton.name or _SEARCH, automaton.start, automaton.final,
                                       list(automaton.transitions))
            decoder.add_fsg(_SEARCH, model)
        else:
            decoder.add_jsgf_string(_SEARCH, jsgf)
    except (ValueError, RuntimeError) as error:
        raise ValueError(f"pocketsphinx cannot load the speech grammar: {error}") from None
    decoder.activate_search(_SEARCH)
    return decoder
