# actors: filled in by its issue (see README, 'Processes').
