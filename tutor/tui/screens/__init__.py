"""The Learn mode screens: home, chapter, help."""
