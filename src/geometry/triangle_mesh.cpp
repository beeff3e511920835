// placeholder: owned by a work-in-progress stage
