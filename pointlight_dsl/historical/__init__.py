"""The 1981 apparatus in reverse: Terak streams replayed, BASIC input decks read back into specs."""
