"""When a word of a partial hypothesis may be given to the dialog: the stability rule.

The recogniser's partial hypothesis changes while audio streams in: the word being spoken appears,
is replaced by a likelier one, and earlier words may be reconsidered when later audio fits another
path better. A word handed to the dialog cannot be taken back, so it is handed over only once it is
*stable*:

    a word is stable when the recogniser has put a segment after it (it has ended), and it and every
    word before it have stayed the same in every partial hypothesis since then, for ``stable_seconds``
    of audio.

Words become stable in order (a word never goes before the one it follows). Its times are those of
the partial segmentation when it became stable. Its confidence is an estimate, since pocketsphinx
computes word posteriors only from the lattice of a whole utterance (the recogniser does not build
it: coldrt.speech.decoder says why): 1 / (1 + the number of times the hypothesis put another word in
its place after it had ended) — 1.0 for a word never reconsidered. (While a word is being spoken its
first phones fit several words: those changes do not count.) The words given at the utterance's end
get the same estimate, a final word differing from the last partial one counting as one change more.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from difflib import SequenceMatcher


@dataclass(frozen=True)
class HeardWord:
    """A word of a partial hypothesis: its text, its first and last frame, and whether a segment follows it."""

    text: str
    first_frame: int
    last_frame: int
    ended: bool


@dataclass(frozen=True)
class StableWord:
    """A word that became stable: where it was, and the estimate of its confidence."""

    word: HeardWord
    confidence: float


class WordStability:
    """Applies the stability rule to the partial hypotheses of one utterance, in audio frames."""

    def __init__(self, stable_frames: int):
        if stable_frames < 0:
            raise ValueError(f"a word stays stable for a non-negative time, not {stable_frames} frames")
        self.stable_frames = stable_frames
        self.given: list[HeardWord] = []  # the words handed over, in order
        self.revised = False  # a hypothesis replaced a word already given (it stays given)
        self._previous: tuple[HeardWord, ...] = ()
        self._ended_since: list[int | None] = []  # per position: the frame since which it is unchanged and ended
        self._changes: Counter[int] = Counter()  # per position: how often another word took its place once ended

    def estimates(self, final: tuple[HeardWord, ...] | None = None) -> list[tuple[HeardWord, float]]:
        """The words of the utterance's ``final`` hypothesis (None: of the last partial one) with the
        estimate of their confidence; a final word that replaces the last partial one counts that change."""
        words = self._previous if final is None else final
        return [(word, self._estimate(position, word.text)) for position, word in enumerate(words)]

    def update(self, hypothesis: tuple[HeardWord, ...], frame: int) -> list[StableWord]:
        """Take the partial hypothesis after ``frame`` frames; the words that became stable, in order."""
        unchanged = _common_prefix(self._previous, hypothesis)
        for position in range(unchanged, min(len(self._previous), len(hypothesis))):
            if self._previous[position].ended and self._previous[position].text != hypothesis[position].text:
                self._changes[position] += 1  # reconsidered after it had ended (candidates before that are normal)
        del self._ended_since[unchanged:]
        for position in range(len(self._ended_since), len(hypothesis)):
            self._ended_since.append(frame if hypothesis[position].ended else None)
        for position in range(unchanged):
            if self._ended_since[position] is None and hypothesis[position].ended:
                self._ended_since[position] = frame
        self._previous = hypothesis
        stable = []
        for position in range(self._next_position(hypothesis), len(hypothesis)):
            since = self._ended_since[position]
            if since is None or frame - since < self.stable_frames:
                break
            stable.append(StableWord(hypothesis[position], self._estimate(position)))
            self.given.append(hypothesis[position])
        return stable

    def remaining(self, final: list[tuple[HeardWord, float]]) -> list[tuple[HeardWord, float]]:
        """Of the utterance's final words, those still to be given (by the rule of ``_next_position``)."""
        return final[self._next_position(tuple(heard for heard, _ in final)):]

    def _next_position(self, hypothesis: tuple[HeardWord, ...]) -> int:
        """Where the words not yet given begin in ``hypothesis``: after the given ones when it begins
        with them. Otherwise the recogniser changed its mind about a given word, which stays given:
        after the hypothesis's last word matched with a given one (aligning the two word sequences),
        or, when none matches, at its first word whose middle comes after the last given word's end."""
        given = [word.text for word in self.given]
        if [word.text for word in hypothesis[: len(given)]] == given:
            return len(given)
        self.revised = True
        matched = [block for block in SequenceMatcher(None, given, [word.text for word in hypothesis],
                                                      autojunk=False).get_matching_blocks() if block.size]
        if matched:
            return matched[-1].b + matched[-1].size
        end = self.given[-1].last_frame
        later = (position for position, word in enumerate(hypothesis) if word.first_frame + word.last_frame > 2 * end)
        return next(later, len(hypothesis))

    def _estimate(self, position: int, text: str | None = None) -> float:
        replaced = text is not None and position < len(self._previous) and self._previous[position].text != text
        return 1.0 / (1 + self._changes[position] + replaced)


def _common_prefix(first: tuple[HeardWord, ...], second: tuple[HeardWord, ...]) -> int:
    """How many leading words the two hypotheses share (by text)."""
    count = 0
    for one, other in zip(first, second):
        if one.text != other.text:
            break
        count += 1
    return count
