/* tests/compile/static_main.c - calls both ARPR_STATIC copies */
int hit_a(void);
int hit_b(void);
int main(void) { return hit_a() && hit_b() ? 0 : 1; }
