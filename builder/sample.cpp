// placeholder: not yet implemented
