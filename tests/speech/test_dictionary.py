"""The bundled pronouncing dictionary, and how names made of words and numbers are said."""

from __future__ import annotations

from coldrt.speech.dictionary import PronouncingDictionary, number_words, spoken_name


def test_the_bundled_dictionary_is_read_once_with_its_first_pronunciations():
    dictionary = PronouncingDictionary.bundled()
    assert PronouncingDictionary.bundled() is dictionary
    assert dictionary.phones("mill") == "M IH L" and dictionary.phones("the") == "DH AH"  # not "the(2)"
    assert "lathe" in dictionary and "infeed" not in dictionary and "the(2)" not in dictionary
    assert dictionary.phones("infeed") is None


def test_a_phrase_of_dictionary_words_is_their_phones_joined():
    dictionary = PronouncingDictionary.bundled()
    assert dictionary.spoken("in feed") == "IH N F IY D"
    assert dictionary.spoken("in feedz") is None and dictionary.spoken("") is None


def test_the_phone_set_is_the_acoustic_models():
    dictionary = PronouncingDictionary.bundled()
    assert len(dictionary.phone_set) == 39 and {"AA", "ZH", "NG"} <= dictionary.phone_set
    assert dictionary.unknown_phones("M IH L PX IH QQ PX") == ("PX", "QQ")


def test_a_dictionary_file(tmp_path):
    path = tmp_path / "small.dict"
    path.write_text("lathe L EY DH\nlathe(2) L EY TH\nmill  M IH L\n", encoding="utf-8")
    dictionary = PronouncingDictionary.read(path)
    assert dictionary.phones("lathe") == "L EY DH" and dictionary.phones("mill") == "M IH L"
    assert dictionary.phone_set == {"L", "EY", "DH", "M", "IH"}


def test_numbers_are_said_as_number_words():
    assert [number_words(n) for n in ("0", "7", "12", "20", "42", "100", "305", "999")] == [
        "zero", "seven", "twelve", "twenty", "forty two", "one hundred", "three hundred five",
        "nine hundred ninety nine"]
    assert number_words("007") == "zero zero seven" and number_words("1234") == "one two three four"


def test_a_name_is_said_as_its_words_numbers_and_short_letters():
    dictionary = PronouncingDictionary.bundled()
    assert spoken_name("mill4", dictionary) == "mill four"
    assert spoken_name("Lathe_12", dictionary) == "lathe twelve"
    assert spoken_name("cnc12b", dictionary) == "c n c twelve b"
    assert spoken_name("infeed", dictionary) is None  # neither a word nor short enough to spell
    assert spoken_name("mill*4", dictionary) is None and spoken_name("", dictionary) is None
