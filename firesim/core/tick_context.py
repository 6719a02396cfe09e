"""What the compiled tick reads that stays the same from tick to tick, as one numba StructRef.

numba types every argument of a compiled call on every call: the batch's 33 static arrays and
the tick's settings and addresses took it about as long as the market's work in a paper
tick. Held in a StructRef, they are typed as one object and unboxed as one pointer; kernels
read `context.arrays` (the `Arrays` NamedTuple) and `context.statics` (a tuple, its order
`Layout.tick_context`'s).
"""

from __future__ import annotations

from numba import njit, types
from numba.experimental import structref
from numba.extending import overload


class _HeldType(types.StructRef):
    """A StructRef whose fields hold values as they are (literal types widened)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


@structref.register
class TickContextType(_HeldType):
    pass


class TickContext(structref.StructRefProxy):
    """A batch's static arrays and the tick's unchanging arguments, as compiled code holds them."""


structref.define_boxing(TickContextType, TickContext)


def _new_context(arrays, statics):  # pragma: no cover - replaced by its overload in compiled code
    raise NotImplementedError


@overload(_new_context)
def _new_context_typed(arrays, statics):  # pragma: no cover - typed by numba
    context_type = TickContextType([("arrays", arrays), ("statics", statics)])

    def build(arrays, statics):
        context = structref.new(context_type)
        context.arrays = arrays
        context.statics = statics
        return context

    return build


@njit(cache=True)
def make_tick_context(arrays, statics) -> TickContext:  # pragma: no cover - compiled
    """The context of these static arrays and settings (the same objects, not copies)."""
    return _new_context(arrays, statics)


@structref.register
class DecisionContextType(_HeldType):
    pass


class DecisionContext(structref.StructRefProxy):
    """A tick context and what a compiled decision made inside the tick keeps from tick to tick
    (the market's pricing buffers and terms): typed as one object, where the buffers as items
    of a tuple cost the dispatch as much again."""


structref.define_boxing(DecisionContextType, DecisionContext)


# Built as `_new_context` is: numba sets a StructRef's fields by their literal names, so each
# type has its own constructor.
def _new_decision_context(tick, kept):  # pragma: no cover - replaced by its overload in compiled code
    raise NotImplementedError


@overload(_new_decision_context)
def _new_decision_context_typed(tick, kept):  # pragma: no cover - typed by numba
    context_type = DecisionContextType([("tick", tick), ("kept", kept)])

    def build(tick, kept):
        context = structref.new(context_type)
        context.tick = tick
        context.kept = kept
        return context

    return build


@njit(cache=True)
def make_decision_context(tick, kept) -> DecisionContext:  # pragma: no cover - compiled
    """`tick` (a `TickContext`) with `kept` (a tuple), the same objects, not copies."""
    return _new_decision_context(tick, kept)
