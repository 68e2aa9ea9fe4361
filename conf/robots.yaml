source: go1
target: tiangou
cards: [go1, tiangou]
