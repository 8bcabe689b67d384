// Configure-time probe (GYROSYN_CPU=auto): exit 0 when this processor runs x86-64-v3 code
// (AVX, AVX2, BMI1/2, F16C, FMA, LZCNT, MOVBE).
int main() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("x86-64-v3") ? 0 : 1;
}
