"""Contact laws: one module per law, a registry keyed by the names users type."""

from .registry import NORMAL, TANGENTIAL, ContactModel, get_model

__all__ = ["NORMAL", "TANGENTIAL", "ContactModel", "get_model"]
