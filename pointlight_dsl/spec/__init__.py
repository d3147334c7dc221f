"""Reading a spec: parser, schema and its fast check, macros, the little languages in strings, units, apparatus, limits."""
