"""Small pymunk environments behind the Gymnasium API, with terminal rendering."""
