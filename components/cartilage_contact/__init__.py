"""CartilageContact: the deformable glenoid cartilage of the paper (eq. 5), no FMI inside."""
