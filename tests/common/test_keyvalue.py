"""Comma-separated lists of the command line: names that hold a comma stay whole."""

import argparse

import pytest

from common.keyvalue import split_list
from scenarios import match, recognize
from scenarios.base import coerce_value


@pytest.mark.parametrize("text, items", [
    ("OM-ELM,OMKC(S,D)", ["OM-ELM", "OMKC(S,D)"]),
    (" a , b ,, c ", ["a", "b", "c"]),
    ("[1,2],{x,y},(p,q)", ["[1,2]", "{x,y}", "(p,q)"]),
    ("f(a,[b,c]),d", ["f(a,[b,c])", "d"]),
    ("", []),
    ("(open,rest", ["(open,rest"]),
])
def test_split_list_splits_only_outside_brackets(text, items):
    assert split_list(text) == items


def test_recognize_learners_option_keeps_omkc_whole():
    args = argparse.Namespace(dataset=None, learners="OM-ELM,OM-2,OMCL,OMKC(S,D)", p=None)
    config = recognize.config_from_args(recognize.default_config(), args)
    assert config["learners"] == ["OM-ELM", "OM-2", "OMCL", "OMKC(S,D)"]


def test_match_methods_option_splits_names():
    args = argparse.Namespace(object=None, individual=None, M=None, prior=None, all=False, methods="OEW, EW")
    assert match.config_from_args(match.default_config(), args)["methods"] == ["OEW", "EW"]


def test_set_list_value_keeps_bracketed_name_whole():
    value = coerce_value("learners", "OM-ELM,OMKC(S,D)", ["OM-ELM"], None, "--set")
    assert value == ["OM-ELM", "OMKC(S,D)"]


@pytest.mark.parametrize("text", ["[OM-ELM,OMKC(S,D)]", " [OM-ELM, OMKC(S,D)] ", '["OM-ELM", "OMKC(S,D)"]'])
def test_set_list_value_in_brackets_without_quotes(text):
    assert coerce_value("learners", text, ["OM-ELM"], None, "--set") == ["OM-ELM", "OMKC(S,D)"]
