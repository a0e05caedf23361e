"""A cell's names in the recogniser's grammar, and the grammar's fillers, when a session starts.

A grammar lists the names of the machines it was written for (``lexicon named_machine``), but the cell
a session runs may have others ("mill4"). Its names of a kind join the grammar's name rules of that
kind (the lexicons called ``named_<kind>``, docs/cold.md) and the words a repair may use, so that
the recogniser hears them instead of mistaking them for another machine's name. The parser knows
only the grammar's names: a cell's name it lacks is heard, then reported by the dialog as not
understood (with the hint to point at the machine) — never taken for a different machine.

The grammar's fillers are added here too, as loops on every state of the automaton (the module keeps
the automaton without them, as they would multiply its size).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from coldrt.cold.tables import SpeechGrammarSpec
from coldrt.speech.dictionary import PronouncingDictionary, spoken_name

if TYPE_CHECKING:  # only their names are read
    from coldrt.cell.cell import Cell
    from coldrt.spatial.scene import ObjectScene

_TOKEN = re.compile(r"[a-z0-9][a-z0-9_'.-]*")  # a name the recogniser's grammar can hold as one word
_REPAIR_WORDS = "word"  # the JSGF rule of the words a repair may use (coldc.codegen.speech_grammar)
_AFTER_WORD = " <fillers>"
FILLER_PROBABILITY = 0.01
"""A filler word's transition probability (the grammar's words have 1): fillers are heard where they
are said, not where a word of the grammar was said unclearly."""


@dataclass(frozen=True)
class CellSpeechGrammar:
    """The recogniser's grammar for one session: the module's, with the cell's names and the fillers."""

    jsgf: str  # spec.jsgf with the names added to the name rules
    pronunciations: tuple[tuple[str, str], ...]  # spec.pronunciations + those of the added names
    unpronounceable: tuple[str, ...]  # names that could not be given phones (reported, not added)
    fsg: str = ""  # what the recogniser loads: spec.fsg with the names added and the fillers looped


def names_of_cell(cell: Cell) -> tuple[tuple[str, str], ...]:
    """(kind, name) of every place of the cell: its own kind ("machine", "source"...) and "location"."""
    return tuple((kind, place.name) for place in cell.locations for kind in (place.kind.value, "location"))


def names_of_scene(scene: ObjectScene) -> tuple[tuple[str, str], ...]:
    """("object", name) of every object of the scene."""
    return tuple(("object", thing.name) for thing in scene.objects)


def names_of_places(cell: Cell | None, scene: ObjectScene | None) -> tuple[tuple[str, str], ...]:
    """(kind, name) of every place a session can be told about: its cell's and its scene's."""
    return (*(names_of_cell(cell) if cell is not None else ()), *(names_of_scene(scene) if scene is not None else ()))


def speech_grammar_for_names(spec: SpeechGrammarSpec, names: Iterable[tuple[str, str]],
                             dictionary: PronouncingDictionary) -> CellSpeechGrammar:
    """``spec`` with the names it lacks added to its name rules of their kind (other names are left out)."""
    rule_words = {rule: _alternatives(spec.jsgf, rule) for rule, _ in spec.name_rules}
    said = set(_alternatives(spec.jsgf, _REPAIR_WORDS)) | {word for phrase in spec.fillers for word in phrase.split()}
    added: dict[str, set[str]] = {}  # JSGF rule -> names added to it
    pronunciations = dict(spec.pronunciations)
    unpronounceable: list[str] = []
    for kind, name in sorted(set(names)):
        word = name.lower()
        rules = [rule for rule, rule_kind in spec.name_rules if rule_kind == kind and word not in rule_words[rule]]
        if not rules or word in said:
            continue
        phones = dictionary.phones(word) or pronunciations.get(word) or dictionary.spoken(
            spoken_name(word, dictionary) or "")
        if not _TOKEN.fullmatch(word) or phones is None:
            if name not in unpronounceable:
                unpronounceable.append(name)
            continue
        if word not in dictionary:
            pronunciations[word] = phones
        for rule in rules:
            added.setdefault(rule, set()).add(word)
    every = sorted({word for words in added.values() for word in words})
    jsgf = spec.jsgf
    for rule, words in sorted(added.items()):
        jsgf = _with_alternatives(jsgf, rule, sorted(words))
    if every:
        jsgf = _with_alternatives(jsgf, _REPAIR_WORDS, every)
    fsg = _with_fillers(_with_names(spec.fsg, rule_words, added), spec.fillers) if spec.fsg else ""
    return CellSpeechGrammar(jsgf, tuple(sorted(pronunciations.items())), tuple(unpronounceable), fsg)


def _definition(jsgf: str, rule: str) -> re.Match[str] | None:
    return re.search(rf"^<{re.escape(rule)}> = (.*);$", jsgf, re.M)


def _alternatives(jsgf: str, rule: str) -> list[str]:
    """The alternatives of a rule written as words, ``(a | b) <fillers>`` or ``a <fillers>`` (each a word,
    or words with fillers between them)."""
    found = _definition(jsgf, rule)
    if found is None:
        return []
    body = found.group(1).removesuffix(_AFTER_WORD)
    if body.startswith("(") and body.endswith(")"):
        body = body[1:-1]
    return body.split(" | ")


def _with_alternatives(jsgf: str, rule: str, words: list[str]) -> str:
    found = _definition(jsgf, rule)
    if found is None:
        return jsgf
    alternatives = " | ".join(sorted(set(_alternatives(jsgf, rule)) | set(words)))
    return f"{jsgf[:found.start(1)]}({alternatives}){_AFTER_WORD}{jsgf[found.end(1):]}"


def _with_names(fsg: str, rule_words: dict[str, list[str]], added: dict[str, set[str]]) -> str:
    """New names wherever every one-word name of their rule goes (the automaton keeps a rule's words
    side by side: same state before, same state after)."""
    lines = fsg.rstrip("\n").split("\n")
    between: dict[tuple[str, str], set[str]] = {}
    for line in lines:
        parts = line.split()
        if parts[0] == "TRANSITION" and len(parts) == 5:
            between.setdefault((parts[1], parts[2]), set()).add(parts[4])
    new = []
    for rule, words in sorted(added.items()):
        names = {word for word in rule_words[rule] if " " not in word}
        for (start, end), said in sorted(between.items()):
            if names and names <= said:
                new += [f"TRANSITION {start} {end} 1.0 {word}" for word in sorted(words)]
    return "\n".join(lines[:-1] + new + lines[-1:]) + "\n"


def _with_fillers(fsg: str, fillers: tuple[str, ...]) -> str:
    """A loop of every filler phrase on every state: fillers may come between any words."""
    lines = fsg.rstrip("\n").split("\n")
    states = int(next(line for line in lines if line.startswith("NUM_STATES")).split()[1])
    trie: dict[tuple[str, ...], int] = {(): 0}  # every beginning of a filler phrase
    for phrase in fillers:
        words = tuple(phrase.split())
        for end in range(1, len(words) + 1):
            trie.setdefault(words[:end], len(trie))
    inner = [prefix for prefix in trie if prefix and any(other[:len(prefix)] == prefix and other != prefix
                                                         for other in trie)]
    complete = {tuple(phrase.split()) for phrase in fillers}
    new = []
    for state in range(states):
        place = {prefix: states + number for number, prefix in enumerate(inner)}
        place[()] = state
        for prefix in trie:
            if not prefix:
                continue
            new.append(f"TRANSITION {place[prefix[:-1]]} {place.get(prefix, state)} {FILLER_PROBABILITY} {prefix[-1]}")
            if prefix in place and prefix in complete and prefix:
                new.append(f"TRANSITION {place[prefix]} {state} 1.0")
        states += len(inner)
    head = [f"NUM_STATES {states}" if line.startswith("NUM_STATES") else line for line in lines[:4]]
    return "\n".join(head + lines[4:-1] + new + lines[-1:]) + "\n"
