"""Analysis and figures (matplotlib, files): the edge of the stack, never imported by guidance."""
