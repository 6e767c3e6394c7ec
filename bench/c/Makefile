CC = gcc
CFLAGS = -O3

case1_loop: case1_loop.c
	$(CC) $(CFLAGS) -o $@ $< -lm

clean:
	rm -f case1_loop
.PHONY: clean
