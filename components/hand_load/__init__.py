"""HandLoad: a weight held in the hand of the straight arm, a load on the humerus."""
