"""The object types as data: hierarchy, reference sizes, typing and predicate rules.

Loaded from ``types.yaml`` (or a file of the same shape); nothing here is hard-coded.
Perception types what it sees with it; ``static_atoms`` gives the static facts (flat,
thin, stackable) of any set of typed names, for perception and planning alike.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from functools import cache, cached_property, lru_cache
from pathlib import Path

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from iropro_drake.errors import UserInputError, invalid
from iropro_drake.knowledge.blocks import block_dims, block_types
from iropro_drake.vocabulary import ELEMENT_TYPE, OBJECT_TYPE, POSITION_TYPE
from iropro_drake.world import Atom

DEFAULT_TYPES_FILE = Path(__file__).with_name("types.yaml")
# Classifications remembered at most (forgotten all at once past this).
CLASSIFIED_REMEMBERED = 4096


class TypingRule(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    cutoff_m: float = Field(gt=0.0)
    sigma_m: float = Field(gt=0.0)
    object_confidence: float = Field(ge=0.0, le=1.0)


class StackRule(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True)

    top: tuple[str, ...]
    under: tuple[str, ...]
    except_: tuple[str, ...] = Field(default=(), alias="except")


class Classification(BaseModel):
    model_config = ConfigDict(frozen=True)

    type: str
    confidence: float
    distance_m: float


class TypeKnowledge(BaseModel):
    """Type hierarchy, reference sizes and the rules for flat/thin/stackable.

    ``domain_types`` are the types the iRoPro planning domain declares from the start
    (``planning.problems.load_partial_domain``); the others (the Tower of Hanoi's discs)
    are added to a domain by the task that needs them.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    hierarchy: dict[str, str]
    domain_types: tuple[str, ...]
    sizes: dict[str, tuple[float, float, float]]
    typing: TypingRule
    flat: tuple[str, ...]
    thin: tuple[str, ...]
    stackable: tuple[StackRule, ...]

    @model_validator(mode="after")
    def _names_known(self):
        known = set(self.hierarchy) | {ELEMENT_TYPE}
        for child, parent in self.hierarchy.items():
            if parent not in known:
                raise ValueError(f"hierarchy: parent {parent!r} of {child!r} is not a type")
        named = [*self.domain_types, *self.sizes, *self.flat, *self.thin]
        for rule in self.stackable:
            named += [*rule.top, *rule.under, *rule.except_]
        unknown = sorted(set(named) - known)
        if unknown:
            raise ValueError(f"unknown type(s) {unknown}; declare them under hierarchy")
        for name in self.sizes:
            if not self.is_a(name, OBJECT_TYPE):
                raise ValueError(f"sizes: {name!r} is not a kind of {OBJECT_TYPE!r}")
        for name in self.domain_types:
            parent = self.hierarchy[name]
            if parent != ELEMENT_TYPE and parent not in self.domain_types:
                raise ValueError(f"domain_types: {name!r} needs its parent {parent!r} too")
        return self

    def sized_only(self, types: Collection[str]) -> TypeKnowledge:
        """The same knowledge with the reference sizes of ``types`` alone: the blocks a
        table can hold (what perception types a box among). The rules are kept."""
        data, kept = self.model_dump(by_alias=True), set(types)
        data["sizes"] = {t: size for t, size in self.sizes.items() if t in kept}
        return TypeKnowledge.model_validate(data)

    def domain_parents(self) -> dict[str, str]:
        """Parent of each of the domain's types (``element`` is the root, not listed)."""
        return {name: self.hierarchy[name] for name in self.domain_types}

    def ancestors(self, type_name: str) -> list[str]:
        """``type_name`` and every type above it, nearest first."""
        chain = [type_name]
        while chain[-1] != ELEMENT_TYPE and len(chain) <= len(self.hierarchy) + 1:
            chain.append(self.hierarchy.get(chain[-1], ELEMENT_TYPE))
        return chain

    def is_a(self, type_name: str, ancestor: str) -> bool:
        return ancestor in self.ancestors(type_name)

    def _any(self, type_name: str, names: tuple[str, ...]) -> bool:
        return any(self.is_a(type_name, name) for name in names)

    def is_flat(self, type_name: str) -> bool:
        return self._any(type_name, self.flat)

    def is_thin(self, type_name: str) -> bool:
        return self._any(type_name, self.thin)

    def can_stack(self, top: str, under: str) -> bool:
        memo = self._stacking  # perception asks for the same pairs in every frame
        if (top, under) not in memo:
            memo[top, under] = any(
                self._any(top, rule.top)
                and self._any(under, rule.under)
                and not self._any(under, rule.except_)
                for rule in self.stackable
            )
        return memo[top, under]

    @cached_property
    def _stacking(self) -> dict[tuple[str, str], bool]:
        return {}

    @cached_property
    def _sorted_sizes(self) -> tuple[list[str], list[tuple[float, ...]]]:
        names = sorted(self.sizes)
        return names, [tuple(float(v) for v in sorted(self.sizes[n])) for n in names]

    @cached_property
    def _upright_sizes(self) -> tuple[list[str], list[tuple[float, ...]]]:
        names = sorted(self.sizes)
        return names, [(*(float(v) for v in sorted(self.sizes[n][:2])), float(self.sizes[n][2]))
                       for n in names]

    @cached_property
    def _classified(self) -> dict[tuple, Classification]:
        return {}

    def classify(self, dims, *, upright: bool = False) -> Classification:
        """Type of a box of size ``dims`` (any order): the reference size nearest to it.

        Sorted sizes are compared with sorted sizes; ``upright``: ``dims`` are (x, y,
        height) of a box standing on its base, and footprints are compared with
        footprints, heights with heights (the end of a BASE, 25 x 40 mm and 40 mm high,
        is no SMALL_DISC lying flat, 42 x 42 mm and 20 mm high). Beyond ``cutoff_m`` the
        box is the generic ``obj``. The confidence of a known type is its share of the Gaussian
        likelihoods (σ = ``sigma_m``) over all types, lowered as the distance nears the
        cutoff; ``obj`` gets the fixed, low ``object_confidence``.
        """
        # Remembered: perception asks for the same boxes several times in a frame.
        memo, key = self._classified, (*dims, upright)
        verdict = memo.get(key)
        if verdict is None:
            if len(memo) >= CLASSIFIED_REMEMBERED:
                memo.clear()
            verdict = memo[key] = self._classify(dims, upright)
        return verdict

    def _classify(self, dims, upright: bool) -> Classification:
        """``classify``, worked out: in plain floats, a handful of sizes (numpy's
        figures: its exp and sum are kept)."""
        if upright:
            names, refs = self._upright_sizes
            measured = [float(v) for v in (*sorted(dims[:2]), dims[2])]
        else:
            names, refs = self._sorted_sizes
            measured = np.sort(np.asarray(dims, dtype=float)).tolist()
        distances = [math.sqrt(_squared_distance(ref, measured)) for ref in refs]
        nearest = min(distances)
        best = distances.index(nearest)
        if nearest > self.typing.cutoff_m:
            return Classification(
                type=OBJECT_TYPE, confidence=self.typing.object_confidence, distance_m=nearest
            )
        log_likelihood = [-0.5 * _squared(d / self.typing.sigma_m) for d in distances]
        likelihood = np.exp(np.array([v - log_likelihood[best] for v in log_likelihood]))
        share = 1.0 / float(likelihood.sum())
        confidence = share * (1.0 - (nearest / self.typing.cutoff_m) ** 2)
        return Classification(type=names[best], confidence=confidence, distance_m=nearest)


def _squared(value: float) -> float:
    return value * value


def _squared_distance(a, b) -> float:
    """Summed in order, as numpy sums a few values."""
    total = 0.0
    for x, y in zip(a, b, strict=True):
        total += _squared(x - y)
    return total


def model_sizes(hierarchy: dict) -> dict[str, tuple[float, float, float]]:
    """Reference sizes of the known types that have a block model (the models are the one
    source of sizes; a types file may still give its own ``sizes``, e.g. in tests)."""
    return {t: block_dims(t) for t in block_types() if t in hierarchy}


def load_types(path: str | Path = DEFAULT_TYPES_FILE) -> TypeKnowledge:
    """Read a types file; a missing or malformed one raises UserInputError naming it."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise UserInputError(f"{path}: cannot read ({error.strerror})") from error
    except yaml.YAMLError as error:
        raise UserInputError(f"{path}: not valid YAML ({error})".replace("\n", " ")) from error
    if isinstance(data, dict) and "sizes" not in data:
        data = {**data, "sizes": model_sizes(data.get("hierarchy") or {})}
    try:
        return TypeKnowledge.model_validate(data)
    except ValidationError as error:
        raise invalid(error, str(path), whole="(top level)") from error


@cache
def default_types() -> TypeKnowledge:
    """The project's own ``types.yaml``, read once."""
    return load_types()


def static_atoms(
    types: Mapping[str, str], knowledge: TypeKnowledge | None = None
) -> frozenset[Atom]:
    """The static facts of the elements ``{name: type}`` by the type rules: ``(flat e)``
    for each flat element; for each object ``o`` (an element that is no position)
    ``(thin o)`` if thin and ``(stackable o e)`` for every other element ``e`` it may be
    put on. Perception (a perceived state) and planning (symbolic scenes) both use it."""
    knowledge = knowledge or default_types()
    # Each type's rules asked once, not once per element (or pair of them).
    by_type: dict[str, list[str]] = {}
    for name, type_name in types.items():
        by_type.setdefault(type_name, []).append(name)
    facts = set()
    for type_name, names in by_type.items():
        if knowledge.is_flat(type_name):
            facts |= {_atom("flat", e) for e in names}
        if knowledge.is_a(type_name, POSITION_TYPE):
            continue
        if knowledge.is_thin(type_name):
            facts |= {_atom("thin", o) for o in names}
        under = [e for other, elements in by_type.items()
                 if knowledge.can_stack(type_name, other) for e in elements]
        facts |= {_atom("stackable", o, e) for o in names for e in under if e != o}
    return frozenset(facts)


@lru_cache(maxsize=4096)
def _atom(predicate: str, *args: str) -> Atom:
    """The atom, made once (perception states the same facts frame after frame)."""
    return Atom(predicate=predicate, args=args)
